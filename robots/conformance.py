"""A robot's conformance check, for a robot plugin (or any :class:`Robot`) before its results are trusted.

:func:`check_robot` returns what is wrong, one line each (empty: conformant):

* **structure**: joint names, finite position limits with lower < upper, positive velocity limits;
* **task**: the task frame exists; per task space, the self-motion joints exist and number ``nq − m`` (m the
  task's dimension);
* **collision geometry**: at least one object, each on a joint of the model, every coal shape of positive size;
* **FK against Pinocchio**: where the robot names its URDF and the model has the URDF's joints, the task frame's
  placement at random configurations equals Pinocchio's from that URDF loaded afresh (1e-9);
* **manifold round trip**: per analytic manifold, at random configurations q within the limits, some branch's
  ``configuration(FK(q), q_s)`` reaches FK(q) (1e-9 m / rad, Pinocchio FK) and ``branch_of(q)``'s gives q back
  (1e-6) on at least 95 % of them.

May import: the rest of ``redbench.robots``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench.robots.base import Robot, self_motion_coordinate

TASK_DIMS = {"xy": 2, "xyz": 3, "pose": 6}
SIZE_ATTRIBUTES = ("radius", "halfLength", "halfSide")


def _structure(robot: Robot) -> list[str]:
    out = []
    lower, upper = robot.q_lower, robot.q_upper
    if len(robot.joint_names) != robot.nq:
        out.append(f"{len(robot.joint_names)} joint names for {robot.nq} coordinates")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower < upper)):
        out.append("position limits: every joint needs finite limits with lower < upper")
    if not np.all(np.asarray(robot.v_max) > 0):
        out.append("velocity limits: every joint needs one > 0")
    return out


def _task(robot: Robot) -> list[str]:
    out = []
    if not robot.model.existFrame(robot.task_frame):
        out.append(f"task frame {robot.task_frame!r} is not a frame of the model")
    for space in robot.task_spaces:
        if space not in TASK_DIMS:
            out.append(f"task space {space!r}: valid ones are {', '.join(TASK_DIMS)}")
            continue
        joints = robot.self_motion_joints.get(space, ())
        unknown = [j for j in joints if j not in robot.joint_names]
        if unknown:
            out.append(f"{space}: self-motion joints {', '.join(unknown)} are not joints of the model")
        if len(joints) != robot.nq - TASK_DIMS[space]:
            out.append(f"{space}: {len(joints)} self-motion joints; the task leaves {robot.nq - TASK_DIMS[space]}")
    return out


def _collision(robot: Robot) -> list[str]:
    objects = list(robot.collision_model.geometryObjects)
    if not objects:
        return ["no collision geometry"]
    out = []
    for g in objects:
        if not 0 <= g.parentJoint < robot.model.njoints:
            out.append(f"collision object {g.name!r} is on joint {g.parentJoint}, not a joint of the model")
        sizes = [np.atleast_1d(getattr(g.geometry, a)) for a in SIZE_ATTRIBUTES if hasattr(g.geometry, a)]
        if any(np.any(s < 0) for s in sizes) or (sizes and all(np.all(s == 0) for s in sizes)
                                                 and type(g.geometry).__name__ not in ("Capsule",)):
            out.append(f"collision object {g.name!r}: a shape of no size")
    return out


def _fk(robot: Robot, configurations: np.ndarray) -> list[str]:
    path = getattr(robot, "urdf_path", None)
    if not path:
        return []
    mjcf = str(path).lower().endswith((".xml", ".mjcf"))
    try:
        fresh = pin.buildModelFromMJCF(str(path)) if mjcf else pin.buildModelFromXML(robot.urdf_text())
    except (RuntimeError, ValueError, OSError):
        return [f"its {'MJCF' if mjcf else 'URDF'} file {path} does not load in Pinocchio"]
    names = [fresh.names[j] for j in range(1, fresh.njoints)]
    if names != list(robot.joint_names) or not fresh.existFrame(robot.task_frame):
        return []  # a model built from the URDF (joints locked or added): nothing to compare against
    data = fresh.createData()
    frame = fresh.getFrameId(robot.task_frame)
    for q in configurations:
        pin.framesForwardKinematics(fresh, data, q)
        mine = robot.frame_placement(q)
        if np.max(np.abs(mine.homogeneous - data.oMf[frame].homogeneous)) > 1e-9:
            return [f"FK of {robot.task_frame} differs from Pinocchio's on {path} at q = {np.round(q, 4).tolist()}"]
    return []


def _round_trip(robot: Robot, configurations: np.ndarray) -> list[str]:
    out = []
    for space, manifold in robot.manifolds.items():
        back, off = 0, 0
        for q in configurations:
            placement = robot.frame_placement(q)
            target = placement if space == "pose" else placement.translation[:TASK_DIMS[space]]
            reached = False
            for branch in manifold.branches:
                point = manifold.configuration(target, self_motion_coordinate(manifold, q), branch, near=q)
                if not point.feasible:
                    continue
                got = robot.frame_placement(point.q)
                error = (np.max(np.abs(pin.log6(placement.actInv(got)).vector)) if space == "pose"
                         else np.max(np.abs(got.translation[:TASK_DIMS[space]] - target)))
                if error > 1e-9:
                    off += 1
                reached = reached or (branch == manifold.branch_of(q) and np.max(np.abs(point.q - q)) < 1e-6)
            back += reached
        if off:
            out.append(f"{space} manifold: {off} solutions miss their target by more than 1e-9 (Pinocchio FK)")
        if back < 0.95 * len(configurations):
            out.append(f"{space} manifold: q found again on its own branch at {back} of {len(configurations)} "
                       "random configurations (at least 95 % expected)")
    return out


def check_robot(robot: Robot, samples: int = 200, seed: int = 0) -> list[str]:
    """What is wrong with ``robot`` (module docstring), one line each; empty when it conforms."""
    problems = _structure(robot) + _task(robot) + _collision(robot)
    if problems:
        return problems
    rng = np.random.default_rng(seed)
    configurations = rng.uniform(robot.q_lower, robot.q_upper, size=(samples, robot.nq))
    return _fk(robot, configurations) + _round_trip(robot, configurations)
