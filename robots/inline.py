"""Robots a scene names inline, from outside the suite: a URDF or MJCF file (Pinocchio reads both) or an
example-robot-data name, with the scene's task frame, locked joints and self-motion joints.

Collision geometry: every collision mesh of the model becomes one capsule fitted to its vertices
(:func:`capsule_fit.fit_capsule`: the principal axis, the least-volume capsule along it holding every vertex,
plus ``capsule_margin``, 2 mm unless the scene says); a primitive shape (box, sphere, cylinder, capsule) is kept
as the model gives it. Joints named in ``locked`` are fixed at their values (``pinocchio.buildReducedModel``).
The robot has no analytic manifold: the stepwise method uses its numeric one on the scene's self-motion joints.
Its published limits are the model file's velocity limits (a URDF's ``<limit velocity>``; MJCF gives none), so
the executability ratios have a velocity limit to compare with; acceleration and jerk limits need a scene's
``[limits]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.robots.base import Robot
from redbench.robots.capsule_fit import capsules_from_meshes
from redbench.robots.limits import JointLimits
from redbench.robots.source_files import mesh_files
from redbench.robots.urdf_joints import continuous_as_revolute, continuous_joints

DEFAULT_CAPSULE_MARGIN_M = 0.002


@dataclass(frozen=True)
class RobotSource:
    """Where an inline robot comes from and how a scene uses it (SI units).

    Attributes:
        name: the robot's name in results.
        erd, urdf, mjcf: exactly one: an example-robot-data name, or a URDF or MJCF file.
        task_frame: the frame whose origin (or pose) is the task.
        task_spaces: the task spaces it supports.
        self_motion: per task space, the joint names of the self-motion variable.
        locked: joint name → the value (rad or m) it is fixed at.
        capsule_margin: added to every fitted capsule's radius (m).
        package_dirs: where a URDF's ``package://`` meshes are found.
    """

    name: str
    task_frame: str
    task_spaces: tuple[str, ...]
    self_motion: dict[str, tuple[str, ...]]
    erd: str | None = None
    urdf: Path | None = None
    mjcf: Path | None = None
    locked: dict[str, float] = field(default_factory=dict)
    capsule_margin: float = DEFAULT_CAPSULE_MARGIN_M
    package_dirs: tuple[Path, ...] = ()


def _load(source: RobotSource) -> tuple[pin.Model, pin.GeometryModel, str]:
    """The full model, its collision geometry and the file it came from; a URDF's continuous joints read as
    revolute ones within ±2π (:mod:`redbench.robots.urdf_joints`)."""
    if source.erd is not None:
        import example_robot_data

        loaded = example_robot_data.load(source.erd)
        path = str(loaded.urdf)
        if not continuous_joints(Path(path).read_text()):
            return loaded.model, loaded.collision_model, path
        dirs = [str(d) for d in Path(path).resolve().parents]  # its package:// paths resolve under its share/
    elif source.urdf is not None:
        path = str(source.urdf)
        dirs = [str(d) for d in source.package_dirs] or [str(Path(path).parent)]
    if source.erd is not None or source.urdf is not None:
        text = continuous_as_revolute(Path(path).read_text())
        model = pin.buildModelFromXML(text)
        return model, pin.buildGeomFromUrdfString(model, text, pin.GeometryType.COLLISION, package_dirs=dirs), path
    path = str(source.mjcf)
    model = pin.buildModelFromMJCF(path)
    return model, pin.buildGeomFromMJCF(model, path, pin.GeometryType.COLLISION), path


def build_inline(source: RobotSource) -> Robot:
    """The :class:`Robot` of ``source`` (module docstring)."""
    model, geometry, path = _load(source)
    if source.locked:
        q_ref = pin.neutral(model)
        ids = []
        for name, value in source.locked.items():
            joint = model.getJointId(name)
            ids.append(joint)
            q_ref[model.idx_qs[joint]] = value
        model, geometry = pin.buildReducedModel(model, geometry, ids, q_ref)
    files = (path, *mesh_files(geometry))  # the model file and every mesh its capsules are fitted to
    geometry = capsules_from_meshes(model, geometry, source.capsule_margin)
    joints = [model.names[j] for j in range(1, model.njoints)]
    return Robot(name=source.name, model=model, collision_model=geometry, task_frame=source.task_frame,
                 task_spaces=source.task_spaces, self_motion_joints=dict(source.self_motion), manifolds={},
                 planar=False, draw_frames=(*joints, source.task_frame), urdf_path=path,
                 package_dirs=tuple(str(d) for d in source.package_dirs), source_files=files,
                 continuous_joints=continuous_joints(Path(path).read_text()) if path.endswith(".urdf") else ())


class RobotSourceError(Exception):
    """A robot source that cannot be built: ``key`` (of the scene's ``[robot]`` table) and what is wrong."""

    def __init__(self, key: str, problem: str):
        super().__init__(f"{key}: {problem}")
        self.key, self.problem = key, problem


def checked_inline(source: RobotSource) -> Robot:
    """:func:`build_inline` with the source checked against the model: the example-robot-data name, the task
    frame, the locked and self-motion joints (each self-motion set of ``nq − task dimension`` joints). Raises
    :class:`RobotSourceError` naming the key and the valid options."""
    if source.erd is not None:
        from example_robot_data.robots_loader import ROBOTS

        if source.erd not in ROBOTS:
            raise RobotSourceError("erd", f"unknown example-robot-data robot {source.erd!r}; known: "
                                          f"{', '.join(sorted(ROBOTS))}")
    try:
        full, _, _ = _load(source)
    except (RuntimeError, ValueError, OSError) as exc:  # Pinocchio's parsers raise RuntimeError or ValueError
        raise RobotSourceError("urdf" if source.urdf else "mjcf" if source.mjcf else "erd",
                               f"cannot be read: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                               ) from None
    names = [full.names[j] for j in range(1, full.njoints)]
    for name in source.locked:
        if name not in names:
            raise RobotSourceError(f"locked.{name}", f"unknown joint; joints: {', '.join(names)}")
    robot = build_inline(source)
    if not robot.model.existFrame(source.task_frame):
        frames = [f.name for f in robot.model.frames if f.name != "universe"]
        raise RobotSourceError("task_frame", f"unknown frame {source.task_frame!r}; frames: {', '.join(frames)}")
    free = list(robot.joint_names)
    for space in source.task_spaces:
        # degrees of freedom are velocities: a continuous joint has nq = 2 (cos, sin) but nv = 1
        wanted = robot.model.nv - {"xy": 2, "xyz": 3, "pose": 6}[space]
        joints = source.self_motion.get(space)
        if wanted < 0:
            raise RobotSourceError("task_spaces", f"a {space} task needs {robot.model.nv - wanted} joints; the "
                                                  f"robot has {robot.model.nv} ({', '.join(free)})")
        if wanted > 0 and joints is None:
            raise RobotSourceError(f"self_motion.{space}", f"missing: {wanted} of the joints {', '.join(free)}")
        if joints is None:
            robot.self_motion_joints[space] = ()  # no spare joint: no self-motion (methods that need one skip)
        for name in joints or ():
            if name not in free:
                raise RobotSourceError(f"self_motion.{space}", f"unknown joint {name!r}; joints: {', '.join(free)}")
        if joints is not None and len(joints) != wanted:
            raise RobotSourceError(f"self_motion.{space}", f"{len(joints)} joints given; a {space} task leaves "
                                                           f"{wanted} of the robot's {robot.model.nv} free")
    _check_velocity_limits(robot, "urdf" if source.urdf else "mjcf" if source.mjcf else "erd")
    return robot


def _check_velocity_limits(robot: Robot, key: str) -> None:
    """Every joint's velocity limit in the model file finite-or-absent and > 0 (a limit of 0 would hold the joint
    still; MJCF gives none: Pinocchio reads +inf)."""
    for name, v in zip(robot.joint_names, np.asarray(robot.model.velocityLimit, float)):
        if not v > 0:
            raise RobotSourceError(key, f"joint {name!r} has a velocity limit of {v:g} in the model file; a joint "
                                        f"that moves needs a limit > 0 (or fix it with locked = {{ {name} = VALUE }})")


def shown_model_path(path) -> str:
    """A model file's path as a reader can find it on any machine: from ``example-robot-data/`` on where it lies in
    that package's share folder, relative to the working folder where it lies under it, else as given."""
    import os

    resolved = Path(str(path)).resolve()
    parts = resolved.parts
    if "example-robot-data" in parts:
        return "/".join(parts[parts.index("example-robot-data"):])
    return os.path.relpath(resolved) if resolved.is_relative_to(Path.cwd()) else str(resolved)


def model_velocity_limits(robot: Robot) -> JointLimits:
    """The robot's published limits as its model file gives them: the velocity limits where every joint has one
    (finite, > 0; an URDF's ``<limit velocity>``), else none; no acceleration or jerk limits (no file says)."""
    velocity = np.asarray(robot.model.velocityLimit, float)
    if velocity.size and np.all(np.isfinite(velocity)):
        return JointLimits(robot.name, velocity=velocity.copy(),
                           source="a robot named inline: the model file's velocity limits; no acceleration or "
                                  "jerk limits known",
                           sources={"velocity": "the model file's velocity limits "
                                                f"({shown_model_path(robot.urdf_path)})"})
    return JointLimits(robot.name, source="a robot named inline: its model file gives no velocity limit for every "
                                          "joint; no limits known")


_BUILT: dict[tuple, Robot] = {}


def inline_robot(source: RobotSource) -> Robot:
    """:func:`checked_inline`, built once per process per source and file content (a private copy each call,
    as ``load_robot`` gives), with the model file's velocity limits as its published ones
    (:func:`model_velocity_limits`)."""
    import hashlib

    files = [p for p in (source.urdf, source.mjcf) if p is not None]
    key = (repr(source), *(hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in files if Path(p).is_file()))
    if key not in _BUILT:
        robot = checked_inline(source)
        robot.limits = model_velocity_limits(robot)
        _BUILT[key] = robot
    return _BUILT[key].private_copy()
