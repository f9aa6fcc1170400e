"""Scene files (``robots/scenes/*.toml``): parsing and validation into a :class:`SceneSpec`.

A scene file gives, in its own ``unit`` for lengths (angles always in rad):

* ``robot`` (a registry name, or a ``[robot]`` table naming a URDF, MJCF or example-robot-data robot inline:
  :mod:`robot_table`), ``task_space``, ``q0`` (numbers or strings such as ``"pi/6"``);
* ``[[obstacles]]``: ``shape`` = circle | sphere | cylinder | box | point, with
  ``centre``, ``radius``, ``length``, ``size``, ``rpy`` as the shape needs, and
  ``criterion`` (bool, default true): whether it enters ``d_min``;
* ``[path]``: ``duration`` (s), ``parts``, ``[[path.segments]]`` of ``type`` line (``to``)
  or arc (``centre``, ``angle`` in rad, optional ``normal``); for ``pose`` tasks a segment may
  also turn the orientation by ``turn`` (rad) about the world axis ``turn_axis`` (default z);
* ``[criterion]``: ``k_p`` (per unit²), ``lambda`` (unit), ``dmin`` = centre | surface,
  optional ``links``: the robot geometries that enter ``d_min`` (default all);
* ``[methods.NAME]``: per-method parameter defaults (SI units).

Every malformed key raises :class:`SceneFileError` naming the file and the key.
"""

from __future__ import annotations

import importlib.util
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from redbench.errors import SceneFileError
from redbench.problem.instance_names import split_instance_name
from redbench.problem.named_files import resolve_named_file, toml_names
from redbench.problem.table_reader import (
    MAX_DURATION_S,
    MAX_FILE_BYTES,
    MAX_K_P,
    MAX_OBSTACLES,
    MAX_PARTS,
    MAX_SEGMENTS,
    TableReader,
)
from redbench.robots.limits import limit_problem

# The robots package holds the scene files (``robots/scenes/`` in a checkout, ``redbench/robots/scenes/`` in a
# wheel); find_spec locates it without importing it.
SCENES_DIR = Path(importlib.util.find_spec("redbench.robots").origin).resolve().parent / "scenes"
UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2}
MIN_SAMPLE_PERIOD_S = 1e-6  # as the methods' PERIOD_PARAM
SHAPES = ("circle", "sphere", "cylinder", "box", "point")
SEGMENT_TYPES = ("line", "arc")
DMIN_MODES = ("centre", "surface")
_TOP_KEYS = {"name", "description", "robot", "unit", "task_space", "q0", "obstacles", "path",
             "criterion", "methods", "reconstructed", "notes", "limits"}


@dataclass(frozen=True)
class ObstacleSpec:
    """An obstacle in SI units. ``centre`` is 3-D (planar files give 2 values, z = 0)."""

    name: str
    shape: str
    centre: np.ndarray
    radius: float = 0.0
    length: float = 0.0
    size: np.ndarray | None = None
    rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    criterion: bool = True

    @property
    def centre_offset(self) -> float:
        """Distance (m) from the obstacle's centre to its surface for round shapes
        (circle, sphere, cylinder: r; point: 0), used for ``d_min`` in the paper's sense."""
        return self.radius if self.shape in ("circle", "sphere", "cylinder") else 0.0


@dataclass(frozen=True)
class SegmentSpec:
    type: str
    to: np.ndarray | None = None
    centre: np.ndarray | None = None
    angle: float = 0.0
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    turn: float = 0.0
    turn_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))


@dataclass(frozen=True)
class CriterionSpec:
    """Eq. 5 in SI: ``H = k_p (d_min − λ)²`` for ``d_min ≤ λ``; ``k_p`` in 1/m², λ in m."""

    k_p: float
    lam: float
    dmin: str = "centre"
    links: tuple[str, ...] | None = None


@dataclass(frozen=True)
class SceneSpec:
    """A validated scene, SI units."""

    name: str
    path: Path
    description: str
    robot: str
    unit: str
    task_space: str
    q0: np.ndarray
    obstacles: tuple[ObstacleSpec, ...]
    duration: float
    parts: int
    segments: tuple[SegmentSpec, ...]
    criterion: CriterionSpec
    method_defaults: dict[str, dict[str, Any]]
    reconstructed: bool
    content: bytes
    limits: dict = field(default_factory=dict)  # [limits]: kind -> per-joint maxima (SI), tightening the robot's
    robot_source: Any = None  # a [robot] table: the RobotSource of a robot named inline (robots.inline)

    @property
    def scale(self) -> float:
        """Metres per unit of the file."""
        return UNITS[self.unit]


def scene_names() -> list[str]:
    """Names of the built-in scene files, sorted."""
    return toml_names(SCENES_DIR)


def resolve_scene_path(name_or_path: str | Path) -> Path:
    """A scene name (``paper-s1``) or a path to a TOML file; unknown names list the known."""
    return resolve_named_file(name_or_path, SCENES_DIR, "scene", SceneFileError)


def _point3(values: np.ndarray) -> np.ndarray:
    return np.append(values, 0.0) if len(values) == 2 else values


def _names(reader: TableReader, name: str) -> tuple[str, ...] | None:
    value = reader.get(name, None)
    if value is None:
        return None
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise reader.fail(name, f"expected a non-empty list of names, got {value!r}")
    return tuple(value)


def _turn(s: TableReader, task_space: str) -> dict[str, Any]:
    """A segment's orientation turn (``turn`` rad about the unit ``turn_axis``): pose tasks only."""
    if not (s.has("turn") or s.has("turn_axis")):
        return {}
    if task_space != "pose":
        raise s.fail("turn" if s.has("turn") else "turn_axis",
                     f"an orientation turn needs task_space = \"pose\", not {task_space!r}")
    axis = s.vector("turn_axis", (3,), [0.0, 0.0, 1.0])
    if np.linalg.norm(axis) == 0:
        raise s.fail("turn_axis", "must be non-zero")
    return {"turn": s.angle("turn") if s.has("turn") else 0.0, "turn_axis": axis / np.linalg.norm(axis)}


def read_scene(name_or_path: str | Path) -> SceneSpec:
    """Read and validate a scene file (by name or path) into SI units; a ``FAMILY#i`` reference is the catalog's
    (:func:`redbench.problem.catalog.read_any_scene`)."""
    if split_instance_name(name_or_path) is not None:
        raise SceneFileError(Path(str(name_or_path)), None, "a family instance: read it through "
                             "redbench.problem.catalog.read_any_scene")
    path = resolve_scene_path(name_or_path)
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise SceneFileError(path, None, f"larger than {MAX_FILE_BYTES} bytes")
        content = path.read_bytes()
    except OSError as exc:
        raise SceneFileError(path, None, f"cannot be read: {exc.strerror or exc}") from None
    return parse_scene(content, path)


def parse_scene(content: bytes, path: Path, scene_name: str | None = None) -> SceneSpec:
    """Validate a scene file's ``content`` (TOML bytes) into SI units; ``path`` names it in errors,
    ``scene_name`` (default: the file's ``name`` key, else its stem) is the scene's name."""
    try:
        raw = tomllib.loads(content.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneFileError(path, None, f"not valid TOML: {exc}") from None
    top = TableReader(path, raw)
    unknown = sorted(set(raw) - _TOP_KEYS)
    if unknown:
        raise top.fail(unknown[0], f"unknown key; valid keys: {', '.join(sorted(_TOP_KEYS))}")
    unit = top.choice("unit", tuple(UNITS))
    scale = UNITS[unit]
    robot, robot_source = top.get("robot"), None
    if isinstance(robot, dict):  # a robot from outside the suite, named inline
        from redbench.problem.robot_table import read_robot_table

        robot_source = read_robot_table(top.sub("robot"), path)
        robot = robot_source.name
    elif not isinstance(robot, str):
        raise top.fail("robot", f"expected a robot name or a [robot] table, got {robot!r}")
    task_space = top.choice("task_space", ("xy", "xyz", "pose"))
    q0 = top.vector("q0", tuple(range(1, 64)))

    obstacles = []
    obstacle_tables = top.table_list("obstacles")
    if len(obstacle_tables) > MAX_OBSTACLES:
        raise top.fail("obstacles", f"at most {MAX_OBSTACLES} obstacles, got {len(obstacle_tables)}")
    for i, table in enumerate(obstacle_tables):
        r = top.item("obstacles", i, table)
        shape = r.choice("shape", SHAPES)
        name = r.get("name", f"obstacle{i}")
        if not isinstance(name, str):
            raise r.fail("name", f"expected a string, got {name!r}")
        centre = _point3(r.length_vector("centre", (2, 3), scale))
        kwargs: dict[str, Any] = {}
        if shape in ("circle", "sphere", "cylinder"):
            if r.has("diameter") and not r.has("radius"):
                kwargs["radius"] = r.length("diameter", scale, positive=True) / 2
            else:
                kwargs["radius"] = r.length("radius", scale, positive=True)
        if shape == "cylinder":
            kwargs["length"] = r.length("length", scale, positive=True)
        if shape == "box":
            kwargs["size"] = r.length_vector("size", (3,), scale)
            if np.any(kwargs["size"] <= 0):
                raise r.fail("size", "every side must be > 0")
        if r.has("rpy"):
            kwargs["rpy"] = r.vector("rpy", (3,))
        criterion = r.get("criterion", True)
        if not isinstance(criterion, bool):
            raise r.fail("criterion", f"expected true or false, got {criterion!r}")
        obstacles.append(ObstacleSpec(name=str(name), shape=shape, centre=centre, criterion=criterion, **kwargs))
    names = [o.name for o in obstacles]
    if len(set(names)) != len(names):
        raise top.fail("obstacles", f"obstacle names must be unique, got {names}")

    p = top.sub("path")
    duration = p.number("duration", positive=True, high=MAX_DURATION_S)
    parts = p.get("parts")
    if isinstance(parts, bool) or not isinstance(parts, int) or not 1 <= parts <= MAX_PARTS:
        raise p.fail("parts", f"expected an integer in [1, {MAX_PARTS}], got {parts!r}")
    if duration / parts < MIN_SAMPLE_PERIOD_S:
        raise p.fail("duration", f"duration / parts = {duration / parts:.3g} s, below the shortest sample period "
                                 f"{MIN_SAMPLE_PERIOD_S:g} s (the methods' `period` has the same bound)")
    segments = []
    seg_tables = p.table_list("segments")
    if not seg_tables or len(seg_tables) > MAX_SEGMENTS:
        raise p.fail("segments", f"between 1 and {MAX_SEGMENTS} segments are needed, got {len(seg_tables)}")
    for i, table in enumerate(seg_tables):
        s = p.item("segments", i, table)
        kind = s.choice("type", SEGMENT_TYPES)
        turn = _turn(s, task_space)
        dims = (2,) if task_space == "xy" else (2, 3)  # a planar task's path lies in z = 0
        if kind == "line":
            segments.append(SegmentSpec("line", to=_point3(s.length_vector("to", dims, scale)), **turn))
        else:
            normal = s.vector("normal", (3,), [0.0, 0.0, 1.0])
            if np.linalg.norm(normal) == 0:
                raise s.fail("normal", "must be non-zero")
            segments.append(SegmentSpec("arc", centre=_point3(s.length_vector("centre", dims, scale)),
                                        angle=s.angle("angle"), normal=normal / np.linalg.norm(normal), **turn))

    c = top.sub("criterion")
    criterion = CriterionSpec(k_p=c.number("k_p", nonnegative=True, high=MAX_K_P) / scale**2,
                              lam=c.length("lambda", scale, positive=True),
                              dmin=c.choice("dmin", DMIN_MODES, "centre"),
                              links=_names(c, "links"))
    methods = top.get("methods", {})
    if not isinstance(methods, dict) or not all(isinstance(v, dict) for v in methods.values()):
        raise top.fail("methods", "expected tables [methods.NAME]")
    limits = {}
    limit_table = top.sub("limits", {})
    limit_table.check_keys({"velocity", "acceleration", "jerk"})
    for kind in limit_table.table:
        values = limit_table.vector(kind, tuple(range(1, 64)), bound=math.inf)  # each checked against its range
        for i, value in enumerate(values):
            problem = limit_problem(kind, float(value))
            if problem:
                raise limit_table.fail(f"{kind}[{i}]", problem)
        limits[kind] = values
    reconstructed = top.get("reconstructed", False)
    if not isinstance(reconstructed, bool):
        raise top.fail("reconstructed", f"expected true or false, got {reconstructed!r}")
    return SceneSpec(
        name=scene_name or top.string("name", path.stem), path=path, description=top.string("description", ""),
        robot=robot, unit=unit, task_space=task_space, q0=q0, obstacles=tuple(obstacles),
        duration=duration, parts=parts, segments=tuple(segments), criterion=criterion,
        method_defaults={k: dict(v) for k, v in methods.items()}, reconstructed=bool(reconstructed), limits=limits,
        content=content, robot_source=robot_source,
    )
