"""Scene families: instance i of a family is a deterministic function of (family file, seed, i).

``FAMILY#i`` names instance i (``planar3r-near-path#42``, or ``path/to/family.toml#42``); every
scene reader takes it (``load_problem``, ``redbench show``, matrices). A draw, with the random
generator ``numpy.random.default_rng([seed, i, attempt])``:

1. **start and q0**: a start point uniform in ``start.box`` and q0 = G(start, θs, branch) on the
   robot's analytic manifold, θs uniform over the start's feasible interval on the branch (drawn or
   given); or q0 uniform per joint in ``start.q0`` (clipped to the limits), the start at FK(q0);
2. **path**: a number of segments, each a line (``line_length`` along a direction drawn uniformly:
   an angle in the plane for planar robots, a unit vector otherwise) or an arc (centre at
   ``arc_radius`` from the current point, perpendicular to the last direction, angle of drawn
   magnitude and sign, in the x-y plane for planar robots or a drawn plane otherwise);
3. **obstacles**: each at a fraction ``at`` of the path's length, moved off the path perpendicular to
   its tangent (a drawn side or direction) so that its surface is ``gap`` from the path point;
4. **criterion**: ``λ = lambda_over_radius ×`` the first obstacle's radius.

The ``window`` layout replaces steps 2–4 by the paper's §4 task with drawn geometry (``WindowFamily``):
a wall of drawn thickness with an opening of drawn sill and height (boxes above and below it, its four
corners the criterion's points) and a quarter arc into it then a line down, of drawn sizes.

A draw is **valid** when ``load_problem``'s checks pass (q0 within the limits, the whole path within
reach of the analytic manifold, no obstacle overlapping the robot at q0), a robot without an analytic
manifold for the task reaches 200 path points by damped least squares within its limits
(``numeric_reach``), and every path point (400
per path) is at least ``obstacles.margin`` from every obstacle's surface. An invalid draw is
rejected and redrawn (attempt + 1); the rejections are counted per instance, and a family whose
draws are rejected more than ``max_rejected_share`` of the time is an error.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.errors import FamilyFileError, InfeasibleProblemError, UnknownNameError
from redbench.problem.family_file import FamilyFile, _range, read_family
from redbench.problem.instance_names import split_instance_name
from redbench.problem.named_files import toml_names

MAX_ATTEMPTS = 1000  # draws per instance before the family is declared unusable
PATH_CHECK_SAMPLES = 400


def families_dir() -> Path:
    """The built-in family files' folder (``robots/families`` in a checkout or in the wheel)."""
    import importlib.util

    return Path(importlib.util.find_spec("redbench.robots").origin).resolve().parent / "families"


def family_names() -> list[str]:
    return toml_names(families_dir())


def resolve_family_path(name_or_path: str | Path) -> Path:
    """A family name (``planar3r-near-path``) or a path to a family file."""
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text:
        path = Path(text)
        if not path.is_file():
            raise FamilyFileError(path, None, "no such family file")
        return path.resolve()
    path = families_dir() / f"{text}.toml"
    if not path.is_file():
        raise UnknownNameError("scene family", text, family_names())
    return path


def instance_reference(name_or_path) -> tuple[Path, int] | None:
    """``(family file, i)`` for a ``FAMILY#i`` name, else None."""
    split = split_instance_name(name_or_path)
    return None if split is None else (resolve_family_path(split[0]), split[1])


@dataclass(frozen=True)
class Instance:
    """A drawn, valid instance: its scene file text and how many draws were rejected before it."""

    family: str
    index: int
    text: str
    rejected: int
    reasons: tuple[str, ...]


def _toml(value) -> str:
    """A TOML value for the scene text: floats by ``repr`` (exact round trip), strings and lists as JSON."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, np.floating, np.integer)):
        return repr(float(value)) if isinstance(value, (float, np.floating)) else str(int(value))
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(str(value))


def _draw(rng: np.random.Generator, spec) -> float:
    lo, hi = _range(spec)
    return float(rng.uniform(lo, hi)) if hi > lo else lo


def _draw_int(rng: np.random.Generator, spec) -> int:
    lo, hi = (spec, spec) if isinstance(spec, int) else spec
    return int(rng.integers(lo, hi + 1))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular(rng: np.random.Generator, direction: np.ndarray, planar: bool) -> np.ndarray:
    """A unit vector perpendicular to ``direction``: in the x-y plane (a side drawn) for planar robots,
    uniform on the circle of perpendiculars otherwise."""
    if planar:
        side = 1.0 if rng.random() < 0.5 else -1.0
        return side * _unit(np.array([-direction[1], direction[0], 0.0]))
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = _unit(np.cross(direction, helper))
    b = np.cross(direction, a)
    phi = rng.uniform(0.0, 2 * math.pi)
    return math.cos(phi) * a + math.sin(phi) * b


def _direction(rng: np.random.Generator, planar: bool) -> np.ndarray:
    if planar:
        phi = rng.uniform(0.0, 2 * math.pi)
        return np.array([math.cos(phi), math.sin(phi), 0.0])
    return _unit(rng.normal(size=3))


class Rejected(Exception):
    """A draw that is not a valid instance (the reason is the message)."""


def _draw_q0(family: FamilyFile, robot, rng: np.random.Generator, scale: float) -> np.ndarray:
    """Step 1 of the module docstring: q0, by the manifold at a drawn start point or per joint."""
    if family.start.box is not None:
        start = np.array([_draw(rng, axis) for axis in family.start.box] + [0.0] * (3 - len(family.start.box)))
        manifold = robot.manifold(family.task_space)
        if manifold is None:
            raise FamilyFileError(family.name, "start.box", f"robot {robot.name!r} has no analytic manifold for "
                                  f"{family.task_space!r}; give start.q0 (joint ranges) instead")
        branch = (manifold.branches[int(rng.integers(len(manifold.branches)))] if family.start.branch == "random"
                  else family.start.branch)
        target = start[:2] * scale if family.task_space == "xy" else start * scale
        interval = manifold.feasible_interval(target, branch=branch)
        if interval is None:
            raise Rejected("start out of reach")
        theta = np.array([rng.uniform(interval.low, interval.high)])
        point = manifold.configuration(target, theta, branch)
        if not point.feasible:
            raise Rejected("no q0 on the drawn branch")
        q0 = point.q
    else:
        if len(family.start.q0) != robot.nq:
            raise FamilyFileError(family.name, "start.q0", f"robot {robot.name!r} has {robot.nq} joints, "
                                  f"start.q0 gives {len(family.start.q0)} ranges")
        q0 = np.clip([_draw(rng, joint) for joint in family.start.q0], robot.q_lower, robot.q_upper)
    return q0


def _draw_scene(family: FamilyFile, robot, rng: np.random.Generator) -> dict:
    """One draw of the family as a scene table (file units); raises :class:`Rejected`."""
    from redbench.problem.scene import UNITS

    scale = UNITS[family.unit]
    planar = robot.planar
    # 1. start and q0
    q0 = _draw_q0(family, robot, rng, scale)
    current = robot.task_point(q0) / scale
    # 2. path
    segments, direction = [], _direction(rng, planar)
    normal_fixed = None if family.path.plane_normal is None else _unit(np.array(family.path.plane_normal, float))
    for _ in range(_draw_int(rng, family.path.segments)):
        kind = family.path.kinds[int(rng.integers(len(family.path.kinds)))]
        if kind == "line":
            direction = _direction(rng, planar)
            end = current + _draw(rng, family.path.line_length) * direction
            segments.append({"type": "line", "to": end[:2] if planar else end})
            current = end
        else:
            normal = np.array([0.0, 0.0, 1.0]) if planar else (normal_fixed if normal_fixed is not None
                                                                 else _direction(rng, False))
            radial = _unit(np.cross(normal, direction) if abs(normal @ direction) < 0.99 else
                           _perpendicular(rng, normal, False))
            centre = current + _draw(rng, family.path.arc_radius) * radial
            angle = _draw(rng, family.path.arc_angle) * (1.0 if rng.random() < 0.5 else -1.0)
            segments.append({"type": "arc", "centre": centre[:2] if planar else centre, "angle": angle,
                             **({} if planar else {"normal": normal})})
            rotation = pin.exp3(normal * angle)
            start_tangent = math.copysign(1.0, angle) * _unit(np.cross(normal, current - centre))
            current = centre + rotation @ (current - centre)
            direction = rotation @ start_tangent
    return {"q0": q0, "segments": segments, "scale": scale}


def _table_path(start: np.ndarray, segments: list[dict]):
    """The path of drawn segment tables (file units; planar points padded with z = 0, an arc's normal z
    unless given), from ``start``, as ``load_problem`` builds it from the scene file (``path.chain``)."""
    from redbench.problem.path import Path as TaskPath
    from redbench.problem.path import chain
    from redbench.problem.scene import SegmentSpec

    def point(values) -> np.ndarray:
        return np.append(values, 0.0) if len(values) == 2 else np.asarray(values)

    specs = [SegmentSpec("line", to=point(seg["to"])) if seg["type"] == "line" else
             SegmentSpec("arc", centre=point(seg["centre"]), angle=seg["angle"],
                         normal=np.asarray(seg.get("normal", [0.0, 0.0, 1.0])))
             for seg in segments]
    return TaskPath(chain(start, specs), 1.0, 1)


def _box_distance(points: np.ndarray, centre: np.ndarray, size: np.ndarray) -> np.ndarray:
    """Distance of each point to an axis-aligned box (0 inside), by hand: ‖max(|p − c| − s/2, 0)‖."""
    return np.linalg.norm(np.maximum(np.abs(points - centre) - size / 2, 0.0), axis=1)


def _window_table(family: FamilyFile, robot, rng: np.random.Generator) -> tuple[dict, np.ndarray]:
    """The window layout (``family_file.WindowFamily``): wall, corner points and the arc-then-line path."""
    from redbench.problem.path import Arc
    from redbench.problem.scene import UNITS

    scale = UNITS[family.unit]
    w = family.window
    q0 = _draw_q0(family, robot, rng, scale)
    start = robot.task_point(q0) / scale
    face, thickness, sill, opening = (_draw(rng, w.face), _draw(rng, w.thickness), _draw(rng, w.sill),
                                      _draw(rng, w.opening))
    radius, drop = _draw(rng, w.arc_radius), _draw(rng, w.drop)
    top, above = sill + opening, 1.0 / scale  # the wall above the opening: 1 m high
    centre = start - np.array([0.0, radius, 0.0])
    line_end = Arc(start, centre, np.array([0.0, 0.0, 1.0]), -math.pi / 2).end - np.array([0.0, drop, 0.0])
    segments = [{"type": "arc", "centre": centre[:2], "angle": -math.pi / 2}, {"type": "line", "to": line_end[:2]}]
    points = _table_path(start, segments).samples(PATH_CHECK_SAMPLES).points
    walls = [("wall-below-window", np.array([face + thickness / 2, sill / 2, 0.0]), np.array([thickness, sill, 10.0])),
             ("wall-above-window", np.array([face + thickness / 2, top + above / 2, 0.0]),
              np.array([thickness, above, 10.0]))]
    for name, c, size in walls:
        clearance = float(_box_distance(points[:, :2], c[:2], size[:2]).min())
        if clearance < w.margin:
            raise Rejected(f"the path passes within {clearance:.3g} {family.unit} of {name} (margin {w.margin:g})")
    obstacles = [{"name": name, "shape": "box", "centre": c[:2], "size": size, "criterion": False}
                 for name, c, size in walls]
    obstacles += [{"name": n, "shape": "point", "centre": c} for n, c in
                  (("A", [face, top]), ("B", [face + thickness, top]), ("C", [face + thickness, sill]),
                   ("D", [face, sill]))]
    criterion = {"k_p": family.criterion.k_p, "lambda": _draw(rng, family.criterion.lambda_),
                 "dmin": family.criterion.dmin}
    if family.criterion.links:
        criterion["links"] = list(family.criterion.links)
    table = {
        "q0": q0, "obstacles": obstacles,
        "path": {"duration": _draw(rng, family.path.duration), "parts": _draw_int(rng, family.path.parts),
                 "segments": segments},
        "criterion": criterion,
    }
    return table, points


def _scene_table(family: FamilyFile, robot, rng: np.random.Generator) -> tuple[dict, np.ndarray]:
    """The drawn scene (as TOML-ready tables) and its path points (file units) for the checks."""
    if family.window is not None:
        return _window_table(family, robot, rng)
    drawn = _draw_scene(family, robot, rng)
    path = _table_path(robot.task_point(drawn["q0"]) / drawn["scale"], drawn["segments"])
    points = path.samples(PATH_CHECK_SAMPLES).points
    # 3. obstacles beside the path
    obstacles = []
    spec = family.obstacles
    for k in range(_draw_int(rng, spec.count)):
        s = _draw(rng, spec.at) * path.length
        ds = 1e-6 * max(path.length, 1e-9)
        tangent = path.point_at_length(min(s + ds, path.length)) - path.point_at_length(max(s - ds, 0.0))
        if np.linalg.norm(tangent) == 0.0:
            raise Rejected("a path of length 0")
        radius = _draw(rng, spec.radius)
        offset = _perpendicular(rng, _unit(tangent), robot.planar)
        centre = path.point_at_length(s) + (radius + _draw(rng, spec.gap)) * offset
        obstacles.append({"name": f"{spec.shape}-{k + 1}", "shape": spec.shape,
                          "centre": centre[:2] if robot.planar else centre, "radius": radius})
    for o in obstacles:
        centre = np.append(o["centre"], 0.0) if len(o["centre"]) == 2 else np.asarray(o["centre"])
        clearance = float(np.min(np.linalg.norm(points - centre, axis=1))) - o["radius"]
        if clearance < spec.margin:
            raise Rejected(f"the path passes within {clearance:.3g} {family.unit} of {o['name']} "
                           f"(margin {spec.margin:g})")
    lam = _draw(rng, family.criterion.lambda_over_radius) * obstacles[0]["radius"]
    table = {
        "q0": drawn["q0"], "obstacles": obstacles,
        "path": {"duration": _draw(rng, family.path.duration), "parts": _draw_int(rng, family.path.parts),
                 "segments": drawn["segments"]},
        "criterion": {"k_p": family.criterion.k_p, "lambda": lam, "dmin": family.criterion.dmin},
    }
    return table, points


def _scene_text(family: FamilyFile, index: int, table: dict) -> str:
    lines = [f"name = {_toml(f'{family.name}#{index}')}",
             f"description = {_toml(f'instance {index} of scene family {family.name}: {family.description}')}",
             f"robot = {_toml(family.robot)}", f"unit = {_toml(family.unit)}",
             f"task_space = {_toml(family.task_space)}", f"q0 = {_toml(table['q0'])}", ""]
    for o in table["obstacles"]:
        lines += ["[[obstacles]]"] + [f"{k} = {_toml(v)}" for k, v in o.items()] + [""]
    lines += ["[path]", f"duration = {_toml(table['path']['duration'])}", f"parts = {table['path']['parts']}", ""]
    for seg in table["path"]["segments"]:
        lines += ["[[path.segments]]"] + [f"{k} = {_toml(v)}" for k, v in seg.items()] + [""]
    lines += ["[criterion]"] + [f"{k} = {_toml(v)}" for k, v in table["criterion"].items()] + [""]
    for method, params in family.methods.items():
        lines += [f"[methods.{method}]"] + [f"{k} = {_toml(v)}" for k, v in params.items()] + [""]
    return "\n".join(lines)


REACH_TOL_M = 1e-9


def numeric_reach(problem, samples: int = 200) -> None:
    """For a robot without an analytic manifold for the task: every one of ``samples`` path points is
    reached within the joint limits by damped least squares (positions only: ``xy``/``xyz``) from the
    previous point's solution, to 1e-9 m; raises :class:`Rejected` naming the first point that is not."""
    robot, data = problem.robot, problem.robot.model.createData()
    rows = problem.robot.task_dim(problem.task_space)
    q = problem.q0.copy()
    for k, point in enumerate(problem.path.samples(samples).points):
        target = point[:rows]
        for _ in range(100):
            error = target - robot.task_point(q, data)[:rows]
            if np.linalg.norm(error) <= REACH_TOL_M:
                break
            J = robot.task_jacobian(q, problem.task_space, data)
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(rows), error), robot.q_lower,
                        robot.q_upper)
        else:
            raise Rejected(f"path point {k} of {samples} not reached within the joint limits")


@cache
def _family(path: Path, content_digest: str) -> FamilyFile:
    family, _ = read_family(path)
    return family


def load_family(path: Path) -> FamilyFile:
    import hashlib

    return _family(path, hashlib.sha256(path.read_bytes()).hexdigest())


def _draw_instance(path: Path, content_digest: str, index: int) -> Instance:
    from redbench.problem.problem import problem_from_spec
    from redbench.problem.scene import parse_scene
    from redbench.robots import load_robot

    family = _family(path, content_digest)
    try:
        robot = load_robot(family.robot)
    except UnknownNameError as exc:
        raise FamilyFileError(path, "robot", str(exc)) from None
    if family.task_space not in robot.task_spaces:
        raise FamilyFileError(path, "task_space", f"robot {robot.name!r} supports {', '.join(robot.task_spaces)}")
    reasons = []
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([family.seed, index, attempt])
        try:
            table, _ = _scene_table(family, robot, rng)
            text = _scene_text(family, index, table)
            spec = parse_scene(text.encode(), Path(f"{path}#{index}"), scene_name=f"{family.name}#{index}")
            problem = problem_from_spec(spec)
            if problem.robot.manifold(problem.task_space) is None:
                numeric_reach(problem)
        except (Rejected, InfeasibleProblemError) as exc:
            reasons.append(str(exc).split(": ", 1)[-1] if isinstance(exc, InfeasibleProblemError) else str(exc))
            continue
        return Instance(family.name, index, text, attempt, tuple(reasons))
    raise FamilyFileError(path, None, f"instance {index}: no valid draw in {MAX_ATTEMPTS} attempts (last: "
                                      f"{reasons[-1]})")


def instance(path: Path, index: int) -> Instance:
    """Instance ``index`` of the family file at ``path``: cached per process, and on disk (one JSON file
    per instance in ``cache_dir()``, keyed by the family file's content and :func:`generator_digest`)."""
    import hashlib

    folder = cache_dir()
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return _instance(path, digest, index, None if folder is None else str(folder))


@cache
def _instance(path: Path, digest: str, index: int, folder: str | None) -> Instance:
    """The process cache over the disk cache (in ``folder``, None: off) over the draw."""
    import hashlib

    cached = None if folder is None else Path(folder) / hashlib.sha256(
        f"{digest}:{generator_digest()}".encode()).hexdigest()[:24] / f"{index}.json"
    if cached is not None and cached.is_file():
        try:
            stored = json.loads(cached.read_text())
            return Instance(**{**stored, "reasons": tuple(stored["reasons"])})
        except (OSError, ValueError, TypeError, KeyError):
            pass  # a damaged cache file: draw again
    drawn = _draw_instance(path, digest, index)
    if cached is not None:
        _write_atomically(cached, json.dumps(drawn.__dict__ | {"reasons": list(drawn.reasons)}))
    return drawn


def cache_dir() -> Path | None:
    """Where drawn instances are kept: ``$REDBENCH_CACHE_DIR``, else ``~/.cache/redbench/instances``;
    ``REDBENCH_CACHE_DIR=""`` turns the disk cache off."""
    import os

    value = os.environ.get("REDBENCH_CACHE_DIR")
    if value == "":
        return None
    return Path(value) if value else Path.home() / ".cache" / "redbench" / "instances"


@cache
def generator_digest() -> str:
    """sha256 of what a draw depends on: the sources of ``redbench.problem`` and ``redbench.robots``
    (with the URDFs), the numpy, pin and coal versions (numpy's generator streams may change) and the BLAS
    kernel families OpenBLAS runs (``redbench.arithmetic``): a draw places obstacles through a finite
    difference of the path, where another kernel's last bits become 1e-10 m of a centre, so a draw made under
    one family is never served under another."""
    import hashlib
    import importlib.util
    from importlib import metadata

    from redbench.arithmetic import blas_kernels

    digest = hashlib.sha256()
    for package in ("redbench.problem", "redbench.robots"):
        root = Path(importlib.util.find_spec(package).origin).parent
        for file in sorted(root.rglob("*")):
            if file.suffix in (".py", ".urdf"):
                digest.update(str(file.relative_to(root)).encode() + b"\0" + file.read_bytes())
    for library in ("numpy", "pin", "coal"):
        digest.update(metadata.version(library).encode())
    digest.update(",".join(blas_kernels()).encode())
    return digest.hexdigest()


def _write_atomically(path: Path, text: str) -> None:
    import os
    import tempfile

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(handle, "w") as out:
            out.write(text)
        os.replace(temporary, path)
    except OSError:
        pass  # no cache where the folder cannot be written: draws are only slower


def instance_scene(path: Path, index: int):
    """The :class:`~redbench.problem.scene.SceneSpec` of instance ``index`` of the family at ``path``."""
    from redbench.problem.scene import parse_scene

    drawn = instance(path, index)
    return parse_scene(drawn.text.encode(), Path(f"{path}#{index}"), scene_name=f"{drawn.family}#{index}")


@dataclass(frozen=True)
class FamilySummary:
    family: str
    instances: int
    rejected: int
    reasons: dict[str, int]

    @property
    def rejected_share(self) -> float:
        return self.rejected / (self.rejected + self.instances)


def summarise(path: Path, count: int, start: int = 0) -> FamilySummary:
    """Draw instances start … start + count − 1 and count the rejections; a family rejecting more than its
    ``max_rejected_share`` of draws raises :class:`FamilyFileError`."""
    family = load_family(path)
    drawn = [instance(path, i) for i in range(start, start + count)]
    reasons: dict[str, int] = {}
    for d in drawn:
        for r in d.reasons:
            key = re.sub(r"-?\d+(\.\d+)?(e-?\d+)?", "N", r)
            reasons[key] = reasons.get(key, 0) + 1
    summary = FamilySummary(family.name, count, sum(d.rejected for d in drawn), reasons)
    if summary.rejected_share > family.max_rejected_share:
        top = ", ".join(f"{k} ({v})" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])[:3])
        raise FamilyFileError(path, "max_rejected_share", f"{summary.rejected} of {summary.rejected + count} draws "
                              f"rejected ({summary.rejected_share:.0%} > {family.max_rejected_share:.0%}): {top}")
    return summary
