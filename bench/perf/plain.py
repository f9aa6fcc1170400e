"""The one function through which a lean floor reads a problem: :func:`lean_inputs`."""

from __future__ import annotations

import numpy as np

from redbench.perf.lean.inputs import LeanInputs


def _plain_target(target):
    """A pose target as ``(R, p)`` arrays, a position target as an array."""
    if hasattr(target, "rotation"):
        return np.array(target.rotation), np.array(target.translation)
    return np.array(target, float)


def lean_inputs(problem, samples=None) -> LeanInputs:
    """The problem as plain arrays and copies of its library objects (see :class:`LeanInputs`), for the
    scene's own samples or ``samples``."""
    samples = problem.samples if samples is None else samples
    dm, robot = problem.distance_model, problem.robot
    offsets = dm.pair_offsets if dm.dmin_mode == "centre" else np.zeros(len(dm.pair_offsets))
    return LeanInputs(
        robot=robot.name, model=robot.model.copy(), geometry=dm.geometry.clone(), frame=robot.task_frame_id,
        task_space=problem.task_space, q0=np.array(problem.q0, float), times=np.array(samples.times, float),
        targets=[_plain_target(problem.sample_target(samples, k)) for k in range(len(samples))],
        start=_plain_target(problem.target(problem.path.start)),
        criterion_offsets=np.where(dm.criterion_mask, offsets, np.inf),
        k_p=float(problem.criterion.k_p), lam=float(problem.criterion.lam),
        q_lower=np.array(robot.q_lower), q_upper=np.array(robot.q_upper), v_max=np.array(robot.v_max),
        self_motion=tuple(robot.self_motion_indices(problem.task_space)))
