"""Joint limits as robot data (``robots/limits/NAME.toml``), each with its source: position, velocity,
acceleration and jerk, per joint in the robot's joint order, SI units (m or rad, per second, per second²,
per second³). A robot's file may leave a kind out (the paper's planar robots have no published acceleration or
jerk limits): what a file does not give is not available, never a guessed number. A scene may tighten them
(``[limits]`` in a scene file, the same keys)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from redbench.errors import RobotFileError

LIMITS_DIR = Path(__file__).resolve().parent / "limits"
KINDS = ("velocity", "acceleration", "jerk")  # derivative order 1, 2, 3
UNITS = {"velocity": "/s", "acceleration": "/s²", "jerk": "/s³"}
# Physical sanity bounds on any maximum a file gives (rad or m per s, s², s³): outside them a limit is a typo
# (a speed limit of 1e-300 rad/s makes every executability ratio astronomical; 1e9 rad/s is no limit).
# Published arm limits lie well inside (Panda: 2.2-2.6 rad/s, 10-20 rad/s², 5000-7500 rad/s³).
LIMIT_RANGES = {"velocity": (1e-3, 1e3), "acceleration": (1e-3, 1e5), "jerk": (1e-3, 1e7)}


def limit_problem(kind: str, value: float) -> str | None:
    """Why ``value`` is not a plausible ``kind`` maximum (SI), or None if it is."""
    low, high = LIMIT_RANGES[kind]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value) or \
            not low <= value <= high:
        return f"must be a number in [{low:g}, {high:g}] (rad or m){UNITS[kind]}, got {value!r}"
    return None


@dataclass(frozen=True)
class JointLimits:
    """Per joint (SI): ``velocity``, ``acceleration``, ``jerk`` maxima (None where not available),
    ``lower``/``upper`` published position limits (None where the file gives none); ``sources`` names where
    each kind comes from, ``source`` the file's own line."""

    robot: str
    velocity: np.ndarray | None = None
    acceleration: np.ndarray | None = None
    jerk: np.ndarray | None = None
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    source: str = ""
    sources: dict[str, str] = field(default_factory=dict)

    def of(self, kind: str) -> np.ndarray | None:
        return getattr(self, kind)


def _positive_vector(path: Path, key: str, kind: str, value, n: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) != n:
        raise RobotFileError(path, key, f"expected a list of {n} numbers (one per joint), got {value!r}")
    for i, v in enumerate(value):
        problem = limit_problem(kind, v)
        if problem:
            raise RobotFileError(path, f"{key}[{i}]", problem)
    return np.array(value, float)


def read_limits(path: Path, nq: int, robot: str) -> JointLimits:
    """Read and check a limits file for a robot of ``nq`` joints: every maximum finite and > 0, one per joint,
    a ``source`` for each kind it gives; a bad one raises :class:`RobotFileError` naming the file and key."""
    try:
        raw = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RobotFileError(path, None, f"cannot be read as TOML: {exc}") from None
    allowed = {"robot", "source", "position", *KINDS}
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise RobotFileError(path, unknown[0], f"unknown key; valid keys: {', '.join(sorted(allowed))}")
    if raw.get("robot") != robot:
        raise RobotFileError(path, "robot", f"expected {robot!r}, got {raw.get('robot')!r}")
    values: dict = {}
    sources: dict[str, str] = {}
    for kind in KINDS:
        if kind not in raw:
            continue
        table = raw[kind]
        if not isinstance(table, dict) or set(table) - {"max", "source"}:
            raise RobotFileError(path, kind, "expected a table with `max` (one per joint) and `source`")
        if "max" not in table:
            raise RobotFileError(path, f"{kind}.max", "missing")
        if not isinstance(table.get("source"), str) or not table["source"].strip():
            raise RobotFileError(path, f"{kind}.source", "missing: say where the limit comes from")
        values[kind] = _positive_vector(path, f"{kind}.max", kind, table["max"], nq)
        sources[kind] = table["source"]
    lower = upper = None
    if "position" in raw:
        table = raw["position"]
        if not isinstance(table, dict) or {"lower", "upper", "source"} - set(table):
            raise RobotFileError(path, "position", "expected a table with `lower`, `upper` and `source`")
        lower, upper = (np.array(table[k], float) if isinstance(table[k], list) and len(table[k]) == nq and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in table[k])
            else None for k in ("lower", "upper"))
        if lower is None or upper is None or np.any(lower >= upper):
            raise RobotFileError(path, "position", f"lower and upper must be {nq} finite numbers each, lower < upper")
        sources["position"] = str(table["source"])
    return JointLimits(robot, values.get("velocity"), values.get("acceleration"), values.get("jerk"), lower, upper,
                       str(raw.get("source", "")), sources)


def robot_limits(robot_name: str, nq: int) -> JointLimits:
    """The limits of a built-in robot from ``robots/limits/NAME.toml``; none at all (every kind not available)
    if it has no file."""
    path = LIMITS_DIR / f"{robot_name}.toml"
    if not path.is_file():
        return JointLimits(robot_name, source="no limits file: not available")
    return read_limits(path, nq, robot_name)


def tightened(limits: JointLimits, scene_limits: dict[str, np.ndarray]) -> JointLimits:
    """``limits`` with a scene's own maxima (already checked: positive, one per joint) where they are lower;
    a kind the robot lacks is taken from the scene."""
    values = {}
    sources = dict(limits.sources)
    for kind in KINDS:
        mine, theirs = limits.of(kind), scene_limits.get(kind)
        if theirs is None:
            values[kind] = mine
            continue
        values[kind] = theirs if mine is None else np.minimum(mine, theirs)
        sources[kind] = f"{sources.get(kind, 'none')}; tightened by the scene"
    return JointLimits(limits.robot, values["velocity"], values["acceleration"], values["jerk"], limits.lower,
                       limits.upper, limits.source, sources)
