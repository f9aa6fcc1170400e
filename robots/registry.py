"""Registry of built-in robots: ``load_robot(name)``. Each is built once per process."""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from redbench.errors import UnknownNameError
from redbench.robots import panda, planar3r, window
from redbench.robots.base import Robot

_BUILDERS: dict[str, Callable[[], Robot]] = {
    "planar3r": planar3r.build,
    "window-manipulator": window.build,
    "panda": panda.build,
}
ROBOT_NAMES = tuple(sorted(_BUILDERS))


@cache
def _cached(name: str) -> Robot:
    return _BUILDERS[name]()


def load_robot(name: str) -> Robot:
    """The robot registered as ``name``; an unknown name lists the known ones.

    Robots are shared (cached); use ``robot.model.createData()`` for private data.
    """
    if name not in _BUILDERS:
        raise UnknownNameError("robot", name, ROBOT_NAMES)
    return _cached(name)
