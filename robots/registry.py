"""Name → robot: the built-in robots, and robot plugins (entry-point group ``redbench.robots``).

A robot plugin is a distribution whose entry point in the group ``redbench.robots`` names a callable that takes
no argument and returns a :class:`~redbench.robots.base.Robot`, e.g. in its ``pyproject.toml``::

    [project.entry-points."redbench.robots"]
    my-arm = "my_package.arm:build"

A plugin never replaces a built-in (its name is refused). Check a plugin robot with
:func:`redbench.robots.conformance.check_robot` (``redbench check-robot NAME``) before trusting its results.

May import: the rest of ``redbench.robots``, ``redbench.errors``.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from importlib.metadata import entry_points
from pathlib import Path

from redbench.errors import RedbenchError, UnknownNameError
from redbench.file_digests import files_digest, tree_files
from redbench.robots.base import Robot
from redbench.robots.iiwa import build as build_iiwa
from redbench.robots.limits import JointLimits, robot_limits
from redbench.robots.panda import build as build_panda
from redbench.robots.planar3r import build as build_planar3r
from redbench.robots.source_files import mesh_files
from redbench.robots.ur5_rail import build as build_ur5_rail
from redbench.robots.window import build as build_window

GROUP = "redbench.robots"
_BUILDERS: dict[str, Callable[[], Robot]] = {
    "planar3r": build_planar3r,
    "window-manipulator": build_window,
    "panda": build_panda,
    "ur5-rail": build_ur5_rail,
    "iiwa": build_iiwa,
}
ROBOT_NAMES = tuple(sorted(_BUILDERS))


def plugin_robots() -> dict[str, str]:
    """Robot plugins installed here: name → its entry point's value (``module:callable``); a name a built-in
    holds is left out."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP) if ep.name not in _BUILDERS}


def refused_plugin_robots() -> dict[str, str]:
    """Robot plugins refused because their name is a built-in's: name → entry point value."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP) if ep.name in _BUILDERS}


def robot_names() -> tuple[str, ...]:
    """Every robot name a scene may give: the built-ins and the installed plugins."""
    return tuple(sorted({*_BUILDERS, *plugin_robots()}))


def plugin_origin(name: str, robot: Robot | None = None) -> str:
    """A robot plugin's distribution, version and one digest of every file it is built from: its package's
    files where the import system finds them (an editable install's real source, not the loader stub its
    distribution records), the distribution's recorded files, and the robot's URDF, visual source and collision
    meshes wherever they lie (``robots.source_files``): a new version, an edited URDF or manifold gives its cells
    new keys."""
    ep = next(ep for ep in entry_points(group=GROUP) if ep.name == name)
    dist = getattr(ep, "dist", None)
    files = [str(f) for f in tree_files(ep.module)]
    files += [str(dist.locate_file(f)) for f in (dist.files or []) if not str(f).endswith((".pyc", "RECORD"))] \
        if dist else []
    if robot is not None:
        files += [robot.urdf_path, robot.visual_source, *robot.source_files, *mesh_files(robot.collision_model)]
    label = f"{dist.metadata['Name']} {dist.version}" if dist is not None else ep.value
    return f"{label} (entry point {ep.value}) sha256:{files_digest(files) or 'no files'}"


def _package_dir(name: str) -> Path:
    import importlib.util

    return Path(importlib.util.find_spec(name).origin).resolve().parent


def _entry_point_label(ep) -> str:
    dist = getattr(ep, "dist", None)
    where = f"distribution {dist.metadata['Name']} {dist.version}" if dist is not None else "no distribution"
    return f"robot plugin {ep.name!r} (entry point {ep.value}, {where})"


def _author_frame(exc: BaseException) -> str:
    """`` at FILE:LINE``: the innermost frame of the exception outside redbench and the standard library's
    importlib (the author's line), or an empty string."""
    import traceback

    suite = [str(_package_dir(p)) for p in ("redbench", "redbench.robots", "redbench.methods")]
    frames = [f for f in traceback.extract_tb(exc.__traceback__)
              if "importlib" not in f.filename and not any(f.filename.startswith(d) for d in suite)]
    if isinstance(exc, SyntaxError) and exc.filename:
        return f" at {exc.filename}:{exc.lineno}"
    return f" at {frames[-1].filename}:{frames[-1].lineno}" if frames else ""


def _plugin_robot(name: str) -> Robot:
    """The robot a plugin's entry point builds; a load or build error raises :class:`RedbenchError` naming the
    entry point, its distribution, the exception and the author's line (never a traceback)."""
    ep = next((ep for ep in entry_points(group=GROUP) if ep.name == name), None)
    if ep is None:
        raise UnknownNameError("robot", name, robot_names())
    try:
        builder = ep.load()
    except Exception as exc:  # ImportError, SyntaxError, AttributeError, or anything its module raises
        raise RedbenchError(f"{_entry_point_label(ep)}: cannot be loaded: {type(exc).__name__}: {exc}"
                            f"{_author_frame(exc)}") from None
    if not callable(builder):
        raise RedbenchError(f"{_entry_point_label(ep)}: names a {type(builder).__name__}, not a callable that "
                            "returns a redbench.robots.Robot")
    try:
        return builder()
    except RedbenchError as exc:
        raise RedbenchError(f"{_entry_point_label(ep)}: {exc}") from None
    except Exception as exc:
        raise RedbenchError(f"{_entry_point_label(ep)}: its builder raised {type(exc).__name__}: {exc}"
                            f"{_author_frame(exc)}") from None


def _check_declared(robot: Robot, label: str) -> None:
    """A plugin robot's task frame, task spaces and self-motion joints exist in its model (else the first cell
    would crash on them); raises :class:`RedbenchError` naming the plugin, the bad name and the valid ones."""
    model = robot.model
    if model.nq != model.nv:
        two = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq != model.joints[j].nv]
        raise RedbenchError(f"{label}: joints {', '.join(two)} have more configuration coordinates than degrees of "
                            "freedom (a URDF continuous joint in Pinocchio); build the model from "
                            "redbench.robots.urdf_joints.continuous_as_revolute(text) and set continuous_joints")
    if not model.existFrame(robot.task_frame):
        frames = ", ".join(f.name for f in model.frames if f.name != "universe")
        raise RedbenchError(f"{label}: task frame {robot.task_frame!r} is not a frame of its model; frames: {frames}")
    joints = list(robot.joint_names)
    for space, names in robot.self_motion_joints.items():
        if space not in ("xy", "xyz", "pose"):
            raise RedbenchError(f"{label}: self-motion joints for unknown task space {space!r}; valid: xy, xyz, pose")
        for joint in names:
            if joint not in joints:
                raise RedbenchError(f"{label}: self-motion joint {joint!r} ({space}) is not a joint of its model; "
                                    f"joints: {', '.join(joints)}")


@cache
def _cached(name: str) -> Robot:
    if name in _BUILDERS:
        robot = _BUILDERS[name]()
        robot.limits = robot_limits(name, robot.nq)
        return robot
    robot = _plugin_robot(name)
    if isinstance(robot, Robot):
        robot.origin = plugin_origin(name, robot)
    if not isinstance(robot, Robot):
        raise RedbenchError(f"robot plugin {name!r} ({plugin_robots()[name]}) returned a {type(robot).__name__}, "
                            "not a redbench.robots.Robot")
    _check_declared(robot, _entry_point_label(next(ep for ep in entry_points(group=GROUP) if ep.name == name)))
    if robot.limits is None:
        robot.limits = JointLimits(name, source=f"robot plugin {plugin_robots()[name]}: no published limits given")
    return robot


def load_robot(name: str) -> Robot:
    """The robot registered as ``name`` (a built-in, or a robot plugin's entry point); an unknown name lists the
    known ones.

    Each call returns a private copy of the robot built once per process (``Robot.private_copy``).
    """
    if name not in _BUILDERS and name not in plugin_robots():
        raise UnknownNameError("robot", name, robot_names())
    return _cached(name).private_copy()
