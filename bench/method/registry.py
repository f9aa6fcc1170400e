"""Method registry: entry-point group ``redbench.methods`` and plugin files loaded by path.

Built-in methods are registered the same way, in ``pyproject.toml``. A method that cannot
be loaded (a missing optional dependency) is listed with the reason; it never breaks the
import of the others.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from collections.abc import Iterable
from importlib.metadata import entry_points
from pathlib import Path
from typing import NamedTuple

from redbench.errors import RedbenchError, UnknownNameError
from redbench.file_digests import files_digest, tree_files
from redbench.method.interface import Method

GROUP = "redbench.methods"
BUILTIN_MODULE_PREFIX = "redbench.methods."
# installed plugins refused at discovery (a built-in's name), "NAME from DIST" → the one-line reason
REFUSED: dict[str, str] = {}
# classes loaded from plugin files in this process (load_plugin_file): name → class, found by get_method too
LOADED_FROM_FILES: dict[str, type[Method]] = {}


def shown_path(path: str | Path) -> str:
    """A plugin's path as people read it: relative to the working folder where it lies under it, else as given
    resolved (never a machine's absolute path for a file of the checkout)."""
    import os

    resolved = Path(path).resolve()
    try:
        return os.path.relpath(resolved) if resolved.is_relative_to(Path.cwd()) else str(resolved)
    except ValueError:
        return str(resolved)


class MethodSource(NamedTuple):
    """A method class and where it comes from.

    Attributes:
        cls: the class.
        origin: for people: ``built-in``, ``DIST VERSION (entry point MODULE:CLASS)`` or ``file PATH``.
        version: what keys the method's results besides the suite's code version: empty for a
            built-in (the code version covers it), ``DIST==VERSION sha256:…`` (of every file the
            distribution installs and of its top-level packages' trees, :func:`distribution_code_files`)
            for an installed plugin, ``sha256:…`` of the file and of the local modules it imports
            (:func:`_local_module_files`) for one loaded by path.
    """

    cls: type[Method]
    origin: str
    version: str


def _files_digest(files: Iterable[Path]) -> str:
    """``sha256:`` and :func:`~redbench.file_digests.files_digest` of ``files``: any edit to any of them, a file
    added or removed, gives another digest."""
    return "sha256:" + (files_digest(files) or "no files")


def distribution_code_files(dist, cls: type) -> list[Path]:
    """Every file an installed plugin's results depend on: the files its distribution installs (its
    RECORD, metadata and bytecode left out) and, for an editable install whose RECORD lists only a path
    hook, the whole tree of each of its top-level modules and of the class's own."""
    files = []
    for f in (dist.files or ()) if dist is not None else ():
        if f.suffix == ".pyc" or any(part.endswith(".dist-info") for part in f.parts):
            continue
        located = Path(dist.locate_file(f))
        if located.is_file():
            files.append(located)
    tops = {cls.__module__.split(".")[0]}
    if dist is not None:
        tops |= {line.strip() for line in (dist.read_text("top_level.txt") or "").splitlines() if line.strip()}
    for top in sorted(tops):
        files += tree_files(top)
    return files


def _local_module_files(folder: Path) -> list[Path]:
    """The files of every imported module under ``folder`` (a file plugin's own and the local helpers it
    imports, with ``from helper import X`` too, where nothing on the plugin's module points back at the
    helper)."""
    folder = folder.resolve()
    files = []
    for module in list(sys.modules.values()):
        path = getattr(module, "__file__", None)
        if path and folder in Path(path).resolve().parents:
            files.append(Path(path))
    return files


def statically_imported_files(plugin: Path) -> list[Path]:
    """The modules beside ``plugin`` that its source imports anywhere (inside functions too, read from the
    source, not from what has been imported so far), and theirs in turn: a helper imported only inside
    ``step()`` keys the cells as one imported at the top does."""
    import ast

    folder, seen, todo = plugin.resolve().parent, set(), [plugin.resolve()]
    while todo:
        path = todo.pop()
        if path in seen or not path.is_file():
            continue
        seen.add(path)
        try:
            tree = ast.parse(path.read_text())
        except (SyntaxError, UnicodeDecodeError, OSError):
            continue
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level else []
            for name in names:
                top = folder / name.split(".")[0]
                todo += [top.with_suffix(".py")] + (sorted(top.rglob("*.py")) if top.is_dir() else [])
    return sorted(seen - {plugin.resolve()})


def _is_builtin(ep) -> bool:
    """An entry point of the suite's own methods (cheap: no metadata parsing)."""
    return ep.value.startswith(BUILTIN_MODULE_PREFIX)


def _distribution(ep) -> tuple[str, str]:
    dist = getattr(ep, "dist", None)
    return (dist.metadata["Name"], dist.version) if dist is not None else ("unknown", "unknown")


def _entry_point_source(ep, cls: type[Method]) -> MethodSource:
    if _is_builtin(ep):
        return MethodSource(cls, "built-in", "")
    name, version = _distribution(ep)
    files = distribution_code_files(getattr(ep, "dist", None), cls)
    return MethodSource(cls, f"{name} {version} (entry point {ep.value})", f"{name}=={version} {_files_digest(files)}")


def discover_sources() -> tuple[dict[str, MethodSource], dict[str, str]]:
    """``(sources, unavailable)``: name → :class:`MethodSource` for the entry points that load, name →
    reason otherwise (an import error, not a Method subclass, or a name two distributions define)."""
    sources: dict[str, MethodSource] = {}
    unavailable: dict[str, str] = {}
    seen: dict[str, str] = {}
    REFUSED.clear()
    installed = sorted(entry_points(group=GROUP), key=lambda ep: not _is_builtin(ep))  # built-ins first
    builtin_names = {ep.name for ep in installed if _is_builtin(ep)}
    for ep in installed:
        where = "redbench (built-in)" if _is_builtin(ep) else f"{_distribution(ep)[0]} (entry point {ep.value})"
        if ep.name in builtin_names and not _is_builtin(ep):  # a plugin never switches a built-in off
            REFUSED[f"{ep.name} from {_distribution(ep)[0]}"] = (
                f"refused: {where} names its method {ep.name!r}, the name of a built-in method (kept); rename the "
                "plugin's method and its entry point")
            continue
        if ep.name in seen:
            unavailable[ep.name] = f"defined twice: by {seen[ep.name]} and by {where}; uninstall or rename one"
            sources.pop(ep.name, None)
            continue
        seen[ep.name] = where
        try:
            cls = ep.load()
        except Exception as exc:  # an optional dependency missing, or a broken plugin
            unavailable[ep.name] = f"{type(exc).__name__}: {exc}"
            continue
        if not (inspect.isclass(cls) and issubclass(cls, Method)):
            unavailable[ep.name] = f"entry point {ep.value!r} is not a redbench Method subclass"
            continue
        sources[ep.name] = _entry_point_source(ep, cls)
    return sources, unavailable


def discover_methods() -> tuple[dict[str, type[Method]], dict[str, str]]:
    """``(methods, unavailable)``: name → class for the installed methods (entry points) that load,
    name → reason for those that do not."""
    sources, unavailable = discover_sources()
    return {name: source.cls for name, source in sources.items()}, unavailable


def load_plugin_file(path: str | Path) -> dict[str, type[Method]]:
    """Import a Python file and return the Method subclasses it defines, by ``name``."""
    path = Path(path)
    if not path.is_file():
        raise RedbenchError(f"plugin file {path} does not exist")
    module_name = f"redbench_plugin_{path.stem}_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)  # the plugin's sibling modules import as they would beside a script
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # a plugin that cannot import is bad input, not a crash
        sys.modules.pop(module_name, None)
        raise RedbenchError(f"plugin file {path} cannot be imported: {type(exc).__name__}: {exc}") from None
    finally:
        if folder in sys.path:
            sys.path.remove(folder)
        sys.path.append(folder)  # a helper imported later, inside step(), is found too (after everything else)
    found = {cls.name: cls for _, cls in inspect.getmembers(module, inspect.isclass)
             if issubclass(cls, Method) and cls is not Method and cls.__module__ == module_name and cls.name}
    if not found:
        raise RedbenchError(f"plugin file {path} defines no Method subclass with a name")
    LOADED_FROM_FILES.update(found)
    return found


def _claim(sources: dict[str, MethodSource], unavailable: dict[str, str], name: str, source: MethodSource) -> None:
    """Register ``source`` under ``name``; a name already taken by another class (an installed
    method, or a method of another plugin) is an error naming both origins."""
    existing = sources.get(name)
    if existing is not None and existing.cls is source.cls:
        return
    taken = existing.origin if existing is not None else ("an installed method" if name in unavailable else None)
    if taken:
        raise RedbenchError(f"method name {name!r} is defined twice: {taken} and {source.origin}; "
                            f"rename the plugin's method (its `name` attribute)")
    sources[name] = source


def method_sources(plugin_files: Iterable[str | Path] = ()) -> tuple[dict[str, MethodSource], dict[str, str]]:
    """The installed methods plus those of ``plugin_files``; a file method whose name is taken (by an
    installed method or another file) is an error naming both origins."""
    sources, unavailable = discover_sources()
    for plugin in plugin_files:
        found = load_plugin_file(plugin)
        digest = _files_digest([Path(plugin), *_local_module_files(Path(plugin).parent),
                                *statically_imported_files(Path(plugin))])
        for name, cls in found.items():
            _claim(sources, unavailable, name, MethodSource(cls, f"file {shown_path(plugin)}", digest))
    return sources, unavailable


def get_method(name: str, plugins: dict[str, type[Method]] | None = None) -> type[Method]:
    """The method class registered as ``name`` (entry points, then ``plugins`` from ``load_plugin_file``;
    without ``plugins``, any class ``load_plugin_file`` loaded in this process); a plugin name that an installed
    method has is an error."""
    sources, unavailable = discover_sources()
    if plugins is None and name not in sources and name not in unavailable and name in LOADED_FROM_FILES:
        return LOADED_FROM_FILES[name]  # loaded by path in this process, named by no installed method
    for plugin_name, cls in (plugins or {}).items():
        _claim(sources, unavailable, plugin_name, MethodSource(cls, f"plugin {cls.__module__}", ""))
    if name in sources:
        return sources[name].cls
    if name in unavailable:
        raise RedbenchError(f"method {name!r} cannot be loaded: {unavailable[name]}")
    raise UnknownNameError("method", name, list(sources) + list(unavailable))


def make_method(name: str, problem=None, plugins: dict[str, type[Method]] | None = None, **overrides) -> Method:
    """Instantiate a method: class defaults, then the scene's ``[methods.NAME]``, then overrides."""
    cls = get_method(name, plugins)
    params = problem.method_defaults(name) if problem is not None else {}
    params.update(overrides)
    return cls(**params)


def check_scene_method_defaults(scene) -> None:
    """Every ``[methods.NAME]`` table of a scene whose NAME is an installed method is a valid parameter set
    for it (names, types, ranges), checked as a matrix checks it; a table of a method not installed here is
    left alone. A bad one raises :class:`SceneFileError` naming the file and the table."""
    from redbench.errors import SceneFileError

    sources, _ = discover_sources()
    for name, defaults in scene.method_defaults.items():
        if name in sources:
            try:
                sources[name].cls(**defaults)
            except RedbenchError as exc:
                raise SceneFileError(scene.path, f"methods.{name}", str(exc)) from None
