"""Benchmark matrices (``bench/matrices/*.toml``): scenes × methods × parameter grids × repeats.

A matrix file::

    name = "paper"
    repeats = 1            # repeats of every cell (part of the key)
    timing_repeats = 5     # timed runs of every cell after a warm-up run

    [[groups]]
    scenes = ["paper-s1", "paper-s2"]     # names or paths; "*" = every scene
    methods = ["stepwise", "gpm"]          # "*" = every registered method
    [groups.params.gpm]                    # per method: a list expands (cartesian product)
    k = [-5e-4, -1e-3]

    [filters]
    exclude = ["window/gpm*"]              # glob patterns on the cell id "scene/method[params]"

    [margins]                              # practical margins of paired comparisons (SI; metrics.PRACTICAL_MARGINS)
    min_clearance_m = 0.001

    confirms = "families"                  # a confirmatory run: the exploratory matrix whose verdicts it tests

A family in ``scenes`` is ``FAMILY:N`` (instances 0 … N−1) or ``FAMILY:START-END`` (instances START … END,
inclusive: fresh instances for a confirmatory run).

Each cell has a key: sha256 of the scene file's content, the method, its parameters, the
repeat, the code version and, for a robot from outside the suite, the files it is built from (an inline robot's
URDF or MJCF and its meshes; a robot plugin's package, model files and meshes): an edited robot reruns its cells.
"""

from __future__ import annotations

import fnmatch
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from redbench.errors import MatrixFileError, RedbenchError
from redbench.problem.catalog import read_any_scene
from redbench.problem.named_files import resolve_named_file, toml_names
from redbench.problem.scene import resolve_scene_path, scene_names
from redbench.problem.table_reader import MAX_FILE_BYTES, TableReader
from redbench.robots import load_robot
from redbench.running.metrics import MAX_PRACTICAL_MARGINS, PRACTICAL_MARGINS
from redbench.running.version import code_version

MATRICES_DIR = Path(__file__).resolve().parent.parent / "matrices"
MAX_CELLS = 100_000  # a matrix expanding to more is refused before it is expanded further
MAX_REPEATS = 1_000
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
_TOP = {"name", "description", "repeats", "timing_repeats", "groups", "filters", "plugins", "margins", "confirms"}
_GROUP = {"scenes", "methods", "params", "repeats", "timing_repeats", "series"}
# "planar3r-near-path:1000" (instances 0 … 999) or "panda-pose-clutter:5000-5199" (5000 … 5199)
_FAMILY_SCENE = re.compile(r"^(?P<family>[^:]+):(?:(?P<start>\d+)-(?P<end>\d+)|(?P<count>\d+))$")
MAX_FAMILY_INSTANCES = 100_000


@dataclass(frozen=True)
class Cell:
    """One cell: run ``method`` with ``params`` on ``scene`` (repeat ``repeat``)."""

    scene: str
    scene_path: str
    method: str
    params: dict[str, Any]
    repeat: int
    timing_repeats: int
    key: str
    plugins: tuple[str, ...] = ()
    resolved_params: dict[str, Any] = field(default_factory=dict)  # every value used (defaults included)
    method_origin: str = ""  # built-in, an installed distribution, or a file
    keep_series: bool = True  # store the per-sample series (False: metrics only, a family's later instances)
    scene_digest: str = ""  # sha256 of the scene's content: a worker may reuse a problem it loaded for it

    @property
    def id(self) -> str:
        return f"{self.scene}/{self.method}{params_label(self.params)}#{self.repeat}"


@dataclass(frozen=True)
class Matrix:
    name: str
    path: Path
    description: str
    cells: tuple[Cell, ...]
    plugins: tuple[str, ...] = field(default=())
    margins: dict[str, float] = field(default_factory=dict)  # the practical margins its reports use (SI)
    confirms: str | None = None  # the exploratory matrix a confirmatory run tests (reports print both side by side)
    only: str | None = None  # the --only pattern that selected ``cells`` (None: the whole matrix)
    matrix_cells: int = 0  # the cells of the whole matrix, before ``only``


def params_label(params: dict[str, Any]) -> str:
    return "[" + ",".join(f"{k}={params[k]}" for k in sorted(params)) + "]" if params else ""


def _robot_version(spec, loaded: dict[str, str]) -> str:
    """What keys a scene's robot beyond the suite's code: "" for a built-in (its code and data are the suite's),
    the plugin's origin (distribution, version, digest of its package and model files), or the digest of an
    inline robot's model and mesh files. Building it here refuses a robot that cannot be built before any cell
    runs (``loaded`` caches by robot)."""
    from redbench.file_digests import files_digest
    from redbench.robots.inline import RobotSourceError, inline_robot
    from redbench.robots.registry import ROBOT_NAMES

    which = repr(spec.robot_source) if spec.robot_source is not None else spec.robot
    if which not in loaded:
        if spec.robot_source is not None:
            try:
                robot = inline_robot(spec.robot_source)
            except RobotSourceError as exc:
                raise MatrixFileError(spec.path, f"robot.{exc.key}", exc.problem) from None
            loaded[which] = f"inline sha256:{files_digest(robot.source_files)}"
        else:
            robot = load_robot(spec.robot)
            loaded[which] = "" if spec.robot in ROBOT_NAMES else robot.origin
    return loaded[which]


def _margin(table: TableReader, metric: str) -> float:
    """A declared practical margin (SI), in ``[0, MAX_PRACTICAL_MARGINS[metric]]``."""
    value, high = table.get(metric), MAX_PRACTICAL_MARGINS[metric]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value <= high:
        raise table.fail(metric, f"expected a number in [0, {high:g}] (m), got {value!r}")
    return float(value)


def canonical_params(params: dict[str, Any]) -> str:
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


def cell_id_key(cell: Cell) -> tuple:
    """What makes two cells of a matrix the same cell: scene file, method, parameters, repeat."""
    return cell.scene_path, cell.method, canonical_params(cell.params), cell.repeat


def cell_key(scene_content: bytes, method: str, params: dict[str, Any], repeat: int, version: str,
             method_version: str = "", timing_repeats: int = 0, robot_version: str = "") -> str:
    """sha256 of (scene file content, method, its fully resolved parameters, repeat, the suite's code
    version, the method's own version: empty for a built-in, distribution and file hash for a
    plugin; the timed runs asked for; the robot's own files: empty for a built-in, the digest of the files a
    robot named inline or a robot plugin is built from), 20 hex digits: changing any of them gives new keys, so
    stale cells are never reused, and an untimed cell is never taken for a timed one."""
    digest = hashlib.sha256()
    parts = [hashlib.sha256(scene_content).hexdigest(), method, canonical_params(params), str(repeat), version,
             method_version, str(timing_repeats)]
    for part in parts + ([robot_version] if robot_version else []):  # a built-in robot keeps its keys
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:20]


def _expand_families(group: TableReader, scenes: list[str], scene_cache: dict,
                     instance_paths: dict[str, tuple[str, int]], draw: bool = True,
                     robot_keys: dict | None = None, loaded: dict | None = None) -> list[str]:
    """``FAMILY:N`` entries expanded into the names ``FAMILY#0`` … ``FAMILY#N−1`` (``FAMILY:START-END`` into
    ``FAMILY#START`` … ``FAMILY#END``), each instance drawn
    (and its content and defaults put in ``scene_cache``); a family that rejects most of its draws,
    or an unknown family, fails naming the group's ``scenes`` key. ``draw=False`` (a listing that only counts
    cells) reads the family file but draws nothing: each instance gets a placeholder content."""
    from redbench.problem.families import instance_scene, load_family, resolve_family_path, summarise

    out = []
    for scene in scenes:
        match = _FAMILY_SCENE.match(str(scene))
        if match is None:
            out.append(scene)
            continue
        if match["count"] is not None:
            start, count = 0, int(match["count"])
            if not 1 <= count <= MAX_FAMILY_INSTANCES:
                raise group.fail("scenes", f"{scene!r}: a family's instance count must be in "
                                           f"[1, {MAX_FAMILY_INSTANCES}]")
        else:
            start, end = int(match["start"]), int(match["end"])
            count = end - start + 1
            if not (end >= start and count <= MAX_FAMILY_INSTANCES and end < 10 * MAX_FAMILY_INSTANCES):
                raise group.fail("scenes", f"{scene!r}: a family's instance range START-END needs START ≤ END < "
                                           f"{10 * MAX_FAMILY_INSTANCES}, at most {MAX_FAMILY_INSTANCES} instances")
        try:
            family_path = resolve_family_path(match["family"])
            if not draw:
                family = load_family(family_path)
                for i in range(start, start + count):
                    name = f"{family.name}#{i}"
                    scene_cache[name] = (f"{family_path}#{i} (not drawn)".encode(), {})
                    instance_paths[name] = (f"{family_path}#{i}", i)
                    out.append(name)
                continue
            summarise(family_path, count, start)
            for i in range(start, start + count):
                spec = instance_scene(family_path, i)
                scene_cache[spec.name] = (spec.content, spec.method_defaults)
                if robot_keys is not None:
                    robot_keys[spec.name] = _robot_version(spec, loaded)
                instance_paths[spec.name] = (f"{family_path}#{i}", i)
                out.append(spec.name)
        except RedbenchError as exc:
            raise group.fail("scenes", str(exc)) from None
    return out


UNCLOSED_SET = "opens a '[' set it never closes, so it would match nothing; close it, or write a literal '[' as '[[]'"


def has_unclosed_set(pattern: str) -> bool:
    """True if a glob opens a ``[`` set it never closes (``fnmatch`` then takes the ``[`` literally, so the
    pattern matches nothing it was meant to); read as ``fnmatch.translate`` does: ``[!]`` and a leading
    ``]`` belong to the set."""
    i, n = 0, len(pattern)
    while i < n:
        if pattern[i] == "[":
            j = i + 1
            if j < n and pattern[j] == "!":
                j += 1
            if j < n and pattern[j] == "]":
                j += 1
            while j < n and pattern[j] != "]":
                j += 1
            if j >= n:
                return True
            i = j
        i += 1
    return False


def matrix_names() -> list[str]:
    return toml_names(MATRICES_DIR)


def resolve_matrix_path(name_or_path: str | Path) -> Path:
    """A matrix name (``paper``) or a path to a matrix TOML file."""
    return resolve_named_file(name_or_path, MATRICES_DIR, "matrix", MatrixFileError)


def _expand_grid(reader: TableReader, method: str) -> list[dict[str, Any]]:
    """The cartesian product of one method's ``[groups.params.METHOD]`` table (a list expands)."""
    grid = reader.sub(method)
    names = sorted(grid.table)
    values = [grid.table[n] if isinstance(grid.table[n], list) else [grid.table[n]] for n in names]
    for n, v in zip(names, values):
        if not v:
            raise grid.fail(n, "an empty list expands to no cells")
    count = math.prod(len(v) for v in values)
    if count > MAX_CELLS:
        raise grid.fail(None, f"the grid expands to {count} parameter sets; at most {MAX_CELLS} cells")
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _resolve_params(reader: TableReader, method: str, cls, scene_defaults: dict, combo: dict) -> dict[str, Any]:
    """Every parameter value the method will run with: class defaults, then the scene's
    ``[methods.NAME]``, then the matrix's; checked here (names, types, ranges) before any cell runs."""
    try:
        return dict(cls(**{**scene_defaults, **combo}).p)
    except RedbenchError as exc:
        raise reader.fail(method, str(exc)) from None


def load_matrix(name_or_path: str | Path, only: str | None = None,
                extra_plugins: tuple[str | Path, ...] = (), draw_instances: bool = True) -> Matrix:
    """Read a matrix file and expand it into cells (validated names, types, parameters; keys computed).

    ``draw_instances=False``: for a listing that only counts cells; family instances are not drawn (their cells
    have placeholder keys and must not be run).

    ``extra_plugins`` are method files loaded by path besides the matrix's own ``plugins`` key (whose
    paths are relative to the matrix file); ``redbench run --plugin FILE.py`` passes them."""
    from redbench.method.registry import method_sources

    path = resolve_matrix_path(name_or_path)
    if only and has_unclosed_set(only):
        raise RedbenchError(f"--only {only!r} {UNCLOSED_SET}")
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise MatrixFileError(path, None, f"larger than {MAX_FILE_BYTES} bytes")
        raw = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MatrixFileError(path, None, f"not valid TOML: {exc}") from None
    except OSError as exc:
        raise MatrixFileError(path, None, f"cannot be read: {exc.strerror or exc}") from None
    top = TableReader(path, raw, error=MatrixFileError)
    top.check_keys(_TOP)
    name = top.string("name", path.stem)
    if not _NAME.fullmatch(name):
        raise top.fail("name", f"{name!r} is not a plain name (letters, digits, '-', '_', '.'; it names the "
                               "default output folder results/NAME)")
    description = top.string("description", "")
    repeats = top.integer("repeats", 1, low=1, high=MAX_REPEATS)
    timing = top.integer("timing_repeats", 3, low=0, high=MAX_REPEATS)
    plugins = tuple(str((path.parent / p).resolve()) for p in top.strings("plugins", [], nonempty=False))
    plugins += tuple(str(Path(p).resolve()) for p in extra_plugins if str(Path(p).resolve()) not in plugins)
    sources, unavailable = method_sources(plugins)
    known_methods = sorted(set(sources) | set(unavailable))
    version = code_version()
    margin_table = top.sub("margins", {})
    margin_table.check_keys(set(PRACTICAL_MARGINS))
    margins = {**PRACTICAL_MARGINS, **{m: _margin(margin_table, m) for m in margin_table.table}}
    confirms = top.string("confirms", "") or None
    if confirms is not None and not _NAME.fullmatch(confirms):
        raise top.fail("confirms", f"{confirms!r} is not a plain matrix name (the exploratory matrix this run tests)")
    filters = top.sub("filters", {})
    filters.check_keys({"exclude"})
    exclude = filters.strings("exclude", [], nonempty=False)
    for i, pattern in enumerate(exclude):
        if has_unclosed_set(pattern):
            raise filters.fail("exclude", f"pattern {i} ({pattern!r}) {UNCLOSED_SET}")
    groups = top.table_list("groups")
    if not groups:
        raise top.fail("groups", "expected at least one [[groups]] table")
    cells: dict[tuple, Cell] = {}
    whole: set[tuple] = set()  # every cell of the matrix, before --only
    scene_cache: dict[Path | str, tuple[bytes, dict]] = {}
    # a family instance's name → ("FAMILY_FILE#i", how workers load it; i)
    instance_paths: dict[str, tuple[str, int]] = {}
    robots_loaded: dict[str, str] = {}
    robot_keys: dict[Path | str, str] = {}  # scene → what keys its robot beyond the suite's code (_robot_version)
    expanded = 0
    for g, table in enumerate(groups):
        group = top.item("groups", g, table)
        group.check_keys(_GROUP)
        group_timing = group.integer("timing_repeats", timing, low=0, high=MAX_REPEATS)
        group_repeats = group.integer("repeats", repeats, low=1, high=MAX_REPEATS)
        scene_list = group.strings("scenes")
        scene_list = scene_names() if scene_list == ["*"] else scene_list
        series_count = group.integer("series", MAX_FAMILY_INSTANCES, low=0, high=MAX_FAMILY_INSTANCES)
        scene_list = _expand_families(group, scene_list, scene_cache, instance_paths, draw_instances, robot_keys,
                                      robots_loaded)
        method_list = group.strings("methods")
        method_list = sorted(sources) if method_list == ["*"] else method_list
        for m in method_list:
            if m not in known_methods:
                raise group.fail("methods", f"unknown method {m!r}; known: {', '.join(known_methods)}")
            if m in unavailable:  # an installed plugin that cannot load: refused before any cell runs
                raise group.fail("methods", f"method {m!r} cannot be loaded: {unavailable[m]}")
        params = group.sub("params", {})
        for m in params.table:
            if m not in method_list:
                raise params.fail(m, f"method {m!r} is not in this group's methods")
        grids = {m: _expand_grid(params, m) if m in params.table else [{}] for m in method_list}
        expanded += len(scene_list) * sum(len(v) for v in grids.values()) * group_repeats
        if expanded > MAX_CELLS:
            raise group.fail(None, f"the matrix expands to {expanded} cells (with repeats) by this group; at most "
                                   f"{MAX_CELLS}")
        for scene in scene_list:
            try:
                if scene in instance_paths:  # a family instance, drawn by _expand_families
                    scene_path = scene
                else:
                    scene_path = resolve_scene_path(scene if not str(scene).endswith(".toml") else path.parent / scene)
                if scene_path not in scene_cache:
                    spec = read_any_scene(scene_path)
                    # a robot that cannot be built refuses the run, not its cells; its files key the cells (a
                    # listing, which runs nothing, builds no robot)
                    robot_keys[scene_path] = _robot_version(spec, robots_loaded) if draw_instances else ""
                    scene_cache[scene_path] = (spec.content, spec.method_defaults)
            except RedbenchError as exc:
                raise group.fail("scenes", str(exc)) from None
            content, defaults = scene_cache[scene_path]
            digest = hashlib.sha256(content).hexdigest()
            instance = instance_paths[scene][1] if scene in instance_paths else None
            keep_series = instance is None or instance < series_count
            for m in method_list:
                source = sources.get(m)
                for combo in grids[m]:
                    resolved = _resolve_params(params, m, source.cls, defaults.get(m, {}), combo) if source else combo
                    method_version = source.version if source else "unavailable"
                    for r in range(group_repeats):
                        key = cell_key(content, m, resolved, r, version, method_version, group_timing,
                                       robot_keys.get(scene_path, ""))
                        cell = Cell(scene if instance is not None else scene_path.stem,
                                    str(scene_path) if instance is None else instance_paths[scene][0], m, combo, r,
                                    group_timing, key,
                                    plugins, resolved, source.origin if source else f"unavailable: {unavailable[m]}",
                                    keep_series, digest)
                        if any(fnmatch.fnmatch(cell.id, pat) for pat in exclude):
                            continue
                        same = cell_id_key(cell)
                        whole.add(same)
                        if only and not fnmatch.fnmatch(cell.id, only) and only not in cell.id:
                            continue
                        if same not in cells or cells[same].timing_repeats < cell.timing_repeats:
                            cells[same] = cell  # a cell asked for by two groups: the one with more timing
    ordered = tuple(sorted(cells.values(), key=lambda c: (c.scene, c.method, canonical_params(c.params), c.repeat)))
    return Matrix(name, path, description, ordered, plugins, margins, confirms, only, len(whole))
