"""Conformance kit for method authors: run ``check_method`` in your own tests.

Checks, on a scene the method declares it can run: finite output of the right shape at every
step, joint position limits respected, determinism (two runs give identical q), and the
problem left unchanged (q0, path samples and obstacle placements).
"""

from __future__ import annotations

import numpy as np

from redbench.method.interface import Method
from redbench.running.simulate import Trajectory, simulate


def _problem_fingerprint(problem) -> tuple:
    placements = tuple(g.placement.homogeneous.tobytes() for g in problem.geometry_model.geometryObjects)
    return (problem.q0.tobytes(), problem.samples.points.tobytes(), problem.samples.times.tobytes(), placements)


def check_method(make: callable, problem) -> Trajectory:
    """Run the conformance checks; ``make()`` returns a fresh, configured method.

    Raises AssertionError naming the failed check; returns the first run's trajectory.
    """
    method: Method = make()
    reason = type(method).cannot_run(problem)
    assert reason is None, f"{method.name} declares it cannot run {problem.name}: {reason}"
    before = _problem_fingerprint(problem)
    first = simulate(problem, method)
    second = simulate(problem, make())
    n = problem.robot.nq
    assert first.q.shape == (len(first.samples), n), f"{method.name}: q has shape {first.q.shape}"
    assert np.all(np.isfinite(first.q)), f"{method.name}: non-finite configuration"
    robot = problem.robot
    assert np.all(first.q >= robot.q_lower - 1e-12) and np.all(first.q <= robot.q_upper + 1e-12), (
        f"{method.name}: joint position limits violated")
    assert np.array_equal(first.q, second.q), f"{method.name}: two runs differ (not deterministic)"
    assert _problem_fingerprint(problem) == before, f"{method.name}: the problem was modified"
    return first
