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

Each cell has a key: sha256 of the scene file's content, the method, its parameters, the
repeat and the code version.
"""

from __future__ import annotations

import fnmatch
import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from redbench.errors import MatrixFileError, UnknownNameError
from redbench.problem.named_files import resolve_named_file, toml_names
from redbench.problem.scene import resolve_scene_path, scene_names
from redbench.running.version import code_version

MATRICES_DIR = Path(__file__).resolve().parent.parent / "matrices"
_TOP = {"name", "description", "repeats", "timing_repeats", "groups", "filters", "plugins"}
_GROUP = {"scenes", "methods", "params"}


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


def params_label(params: dict[str, Any]) -> str:
    return "[" + ",".join(f"{k}={params[k]}" for k in sorted(params)) + "]" if params else ""


def canonical_params(params: dict[str, Any]) -> str:
    return json.dumps(params, sort_keys=True, separators=(",", ":"))


def cell_key(scene_content: bytes, method: str, params: dict[str, Any], repeat: int, version: str) -> str:
    """sha256 of (scene file content, method, parameters, repeat, code version), 20 hex digits."""
    digest = hashlib.sha256()
    for part in (hashlib.sha256(scene_content).hexdigest(), method, canonical_params(params), str(repeat), version):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:20]


def matrix_names() -> list[str]:
    return toml_names(MATRICES_DIR)


def resolve_matrix_path(name_or_path: str | Path) -> Path:
    """A matrix name (``paper``) or a path to a matrix TOML file."""
    return resolve_named_file(name_or_path, MATRICES_DIR, "matrix", MatrixFileError)


def _expand_grid(path: Path, key: str, grid: dict[str, Any]) -> list[dict[str, Any]]:
    if not isinstance(grid, dict):
        raise MatrixFileError(path, key, "expected a table of parameter values or lists")
    names = sorted(grid)
    values = [grid[n] if isinstance(grid[n], list) else [grid[n]] for n in names]
    for n, v in zip(names, values):
        if not v:
            raise MatrixFileError(path, f"{key}.{n}", "an empty list expands to no cells")
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def load_matrix(name_or_path: str | Path, only: str | None = None,
                extra_plugins: tuple[str | Path, ...] = ()) -> Matrix:
    """Read a matrix file and expand it into cells (validated names, keys computed).

    ``extra_plugins`` are method files loaded by path besides the matrix's own ``plugins`` key (whose
    paths are relative to the matrix file); ``redbench run --plugin FILE.py`` passes them."""
    from redbench.method.registry import discover_methods, load_plugin_file

    path = resolve_matrix_path(name_or_path)
    try:
        raw = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MatrixFileError(path, None, f"not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - _TOP)
    if unknown:
        raise MatrixFileError(path, unknown[0], f"unknown key; valid keys: {', '.join(sorted(_TOP))}")
    repeats = raw.get("repeats", 1)
    timing = raw.get("timing_repeats", 3)
    for name, value in (("repeats", repeats), ("timing_repeats", timing)):
        if isinstance(value, bool) or not isinstance(value, int) or value < (1 if name == "repeats" else 0):
            raise MatrixFileError(path, name, f"expected a {'positive' if name == 'repeats' else 'non-negative'} "
                                 f"integer, got {value!r}")
    plugins = tuple(str((path.parent / p).resolve()) for p in raw.get("plugins", []))
    plugins += tuple(str(Path(p).resolve()) for p in extra_plugins if str(Path(p).resolve()) not in plugins)
    methods, unavailable = discover_methods()
    for plugin in plugins:
        methods.update(load_plugin_file(plugin))
    known_methods = sorted(set(methods) | set(unavailable))
    version = code_version()
    exclude = raw.get("filters", {}).get("exclude", [])
    cells: dict[str, Cell] = {}
    groups = raw.get("groups", [])
    if not isinstance(groups, list) or not groups:
        raise MatrixFileError(path, "groups", "expected at least one [[groups]] table")
    for g, group in enumerate(groups):
        prefix = f"groups[{g}]"
        bad = sorted(set(group) - _GROUP)
        if bad:
            raise MatrixFileError(path, f"{prefix}.{bad[0]}", f"unknown key; valid keys: {', '.join(sorted(_GROUP))}")
        scene_list = group.get("scenes", [])
        scene_list = scene_names() if scene_list == ["*"] else scene_list
        method_list = group.get("methods", [])
        method_list = sorted(methods) if method_list == ["*"] else method_list
        if not scene_list or not method_list:
            raise MatrixFileError(path, f"{prefix}.{'scenes' if not scene_list else 'methods'}", "empty list")
        for m in method_list:
            if m not in known_methods:
                raise MatrixFileError(path, f"{prefix}.methods",
                                      f"unknown method {m!r}; known: {', '.join(known_methods)}")
        params = group.get("params", {})
        for m in params:
            if m not in method_list:
                raise MatrixFileError(path, f"{prefix}.params.{m}", f"method {m!r} is not in this group's methods")
        for scene in scene_list:
            try:
                scene_path = resolve_scene_path(scene if not str(scene).endswith(".toml") else path.parent / scene)
            except UnknownNameError as exc:
                raise MatrixFileError(path, f"{prefix}.scenes", str(exc)) from None
            content = scene_path.read_bytes()
            for m in method_list:
                for combo in _expand_grid(path, f"{prefix}.params.{m}", params.get(m, {})):
                    for r in range(repeats):
                        key = cell_key(content, m, combo, r, version)
                        cell = Cell(scene_path.stem, str(scene_path), m, combo, r, timing, key, plugins)
                        if any(fnmatch.fnmatch(cell.id, pat) for pat in exclude):
                            continue
                        if only and not fnmatch.fnmatch(cell.id, only) and only not in cell.id:
                            continue
                        cells.setdefault(key, cell)
    ordered = tuple(sorted(cells.values(), key=lambda c: (c.scene, c.method, canonical_params(c.params), c.repeat)))
    return Matrix(str(raw.get("name", path.stem)), path, str(raw.get("description", "")), ordered, plugins)
