"""Which lean floor (``lean/floors.py``) stands for a configured built-in method, and where it can run.

A floor does its method's work with nothing of the suite around it: it reads the problem as plain
data (``plain.lean_inputs``) and calls only Pinocchio, coal, numpy, math, qpsolvers and daqp. ``redbench
perf`` checks that its trajectory equals the method's to 1e-9 before timing it, so method / floor
measures the framework, not the algorithm.
"""

from __future__ import annotations

import numpy as np

from redbench.perf.lean.floors import GPMFloor, QPFloor, StepwiseFloor, closed_form


def floor_for(method) -> object | None:
    """The floor of a configured built-in method (same parameters), or None where there is none
    (a plugin or peer, a GPM with feedback)."""
    p = method.p
    if method.name == "stepwise":
        return StepwiseFloor(p["k"], p["rule"], p["manifold"])
    if method.name in ("gpm", "gpm-adaptive", "gpm-improved") and p.get("feedback", 0.0) == 0.0:
        if method.name == "gpm":
            return GPMFloor(k=p["k"])
        if method.name == "gpm-adaptive":
            return GPMFloor(psi=p["psi"])
        return GPMFloor(psi=p["psi"], tolerance=p["tolerance"], max_iterations=p["max_iterations"])
    if method.name == "qp":
        return QPFloor(p["solver"], p["feedback"], p["regularization"], p["d_influence"], p["d_safety"], p["xi"],
                       p["substep"])
    return None


def floor_cannot_run(floor, problem, inputs) -> str | None:
    """Why the floor cannot stand for its method here, or None. The stepwise floor has the closed forms
    of the planar 3R, the Panda's pose task and the UR5 on its rail; on another robot with an analytic
    manifold the method's manifold is not the floor's numeric one."""
    if not isinstance(floor, StepwiseFloor):
        return None
    analytic = problem.robot.manifold(problem.task_space) is not None and floor.manifold_name != "numeric"
    if analytic and closed_form(inputs) is None:
        return f"no lean closed form of {inputs.robot!r}'s manifold"
    n_other = inputs.model.nq - len(inputs.self_motion)
    if not analytic and n_other != problem.robot.task_dim(inputs.task_space):
        return "the numeric manifold needs a square sub-problem"
    return None


def floor_trajectory(inputs, floor) -> np.ndarray:
    """The floor's configurations along the inputs' samples (K × nq)."""
    floor.reset(inputs)
    qs = [np.array(inputs.q0, float)]
    for k in range(1, len(inputs.times)):
        qs.append(np.array(floor.step(inputs.targets[k], float(inputs.times[k] - inputs.times[k - 1])), float))
    return np.array(qs)
