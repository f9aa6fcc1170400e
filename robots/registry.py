"""Registry of built-in robots: ``load_robot(name)``. Each is built once per process and handed
out as a private copy, so no holder can change another's robot."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from redbench.errors import UnknownNameError
from redbench.robots.base import Robot
from redbench.robots.limits import robot_limits
from redbench.robots.panda import build as build_panda
from redbench.robots.planar3r import build as build_planar3r
from redbench.robots.ur5_rail import build as build_ur5_rail
from redbench.robots.window import build as build_window

_BUILDERS: dict[str, Callable[[], Robot]] = {
    "planar3r": build_planar3r,
    "window-manipulator": build_window,
    "panda": build_panda,
    "ur5-rail": build_ur5_rail,
}
ROBOT_NAMES = tuple(sorted(_BUILDERS))


@cache
def _cached(name: str) -> Robot:
    robot = _BUILDERS[name]()
    robot.limits = robot_limits(name, robot.nq)
    return robot


def load_robot(name: str) -> Robot:
    """The robot registered as ``name``; an unknown name lists the known ones.

    Each call returns a private copy of the robot built once per process (``Robot.private_copy``).
    """
    if name not in _BUILDERS:
        raise UnknownNameError("robot", name, ROBOT_NAMES)
    return _cached(name).private_copy()
