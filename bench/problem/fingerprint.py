"""A deep fingerprint of a problem: everything a method could change that the harness relies on.

The harness measures a cell with a problem of its own, so a method that edits what it was handed
cannot bend the measurement; the fingerprint then tells whether the method's problem is still the
one it was handed (``changed_parts``), and a cell whose method changed it fails, naming the part.
"""

from __future__ import annotations

import hashlib

import numpy as np

SHAPE_ATTRIBUTES = ("radius", "halfLength", "halfSide")


def _digest(*values) -> str:
    h = hashlib.sha256()
    for value in values:
        if isinstance(value, np.ndarray):
            h.update(value.dtype.str.encode() + str(value.shape).encode())
            h.update(np.ascontiguousarray(value).tobytes())
        else:
            h.update(repr(value).encode())
        h.update(b"\0")
    return h.hexdigest()


def _geometry(model) -> str:
    """Every geometry object's name, parent joint, placement, shape type and size."""
    parts = []
    for g in model.geometryObjects:
        shape = g.geometry
        size = [np.atleast_1d(np.asarray(getattr(shape, a), float)) for a in SHAPE_ATTRIBUTES if hasattr(shape, a)]
        parts += [g.name, int(g.parentJoint), np.asarray(g.placement.homogeneous), type(shape).__name__, *size]
    pairs = [(int(p.first), int(p.second)) for p in model.collisionPairs]
    return _digest(*parts, pairs)


def problem_fingerprint(problem) -> dict[str, str]:
    """Named digests of the problem's parts (robot model and limits, robot and obstacle geometry,
    distance model, criterion, q0, path samples, scene defaults)."""
    robot, model, dm = problem.robot, problem.robot.model, problem.distance_model
    return {
        "robot joint limits": _digest(np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit),
                                      np.asarray(model.velocityLimit), np.asarray(model.effortLimit)),
        "robot kinematics": _digest(*[np.asarray(p.homogeneous) for p in model.jointPlacements],
                                    *[np.asarray(f.placement.homogeneous) for f in model.frames],
                                    robot.task_frame, robot.self_motion_joints,
                                    *([robot.origin] if getattr(robot, "origin", "") else [])),
        "robot geometry": _geometry(robot.collision_model),
        "scene geometry (robot and obstacles)": _geometry(dm.geometry),
        "distance model": _digest(dm.pair_obstacle, np.asarray(dm.pair_offsets), np.asarray(dm.criterion_mask),
                                  dm.dmin_mode, dm.model is model),
        "criterion": _digest(type(problem.criterion).__name__, problem.criterion.k_p, problem.criterion.lam),
        "q0": _digest(np.asarray(problem.q0)),
        "path samples": _digest(np.asarray(problem.samples.times), np.asarray(problem.samples.points),
                                np.asarray(problem.start_orientation)),
        "task space": _digest(problem.task_space),
        "scene method defaults": _digest(sorted((k, sorted(v.items())) for k, v in
                                                problem.scene.method_defaults.items())),
    }


def changed_parts(before: dict[str, str], after: dict[str, str]) -> list[str]:
    """The names of the parts whose digest differs."""
    return [name for name in before if after.get(name) != before[name]]
