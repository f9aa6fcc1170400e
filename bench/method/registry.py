"""Method registry: entry-point group ``redbench.methods`` and plugin files loaded by path.

Built-in methods are registered the same way, in ``pyproject.toml``. A method that cannot
be loaded (a missing optional dependency) is listed with the reason; it never breaks the
import of the others.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from importlib.metadata import entry_points
from pathlib import Path

from redbench.errors import RedbenchError, UnknownNameError
from redbench.method.interface import Method

GROUP = "redbench.methods"


def discover_methods() -> tuple[dict[str, type[Method]], dict[str, str]]:
    """``(methods, unavailable)``: name → class for those that load, name → reason otherwise."""
    methods: dict[str, type[Method]] = {}
    unavailable: dict[str, str] = {}
    for ep in entry_points(group=GROUP):
        try:
            cls = ep.load()
        except Exception as exc:  # an optional dependency missing, or a broken plugin
            unavailable[ep.name] = f"{type(exc).__name__}: {exc}"
            continue
        if not (inspect.isclass(cls) and issubclass(cls, Method)):
            unavailable[ep.name] = f"entry point {ep.value!r} is not a redbench Method subclass"
            continue
        methods[ep.name] = cls
    return methods, unavailable


def load_plugin_file(path: str | Path) -> dict[str, type[Method]]:
    """Import a Python file and return the Method subclasses it defines, by ``name``."""
    path = Path(path)
    if not path.is_file():
        raise RedbenchError(f"plugin file {path} does not exist")
    module_name = f"redbench_plugin_{path.stem}_{abs(hash(str(path.resolve())))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # a plugin that cannot import is bad input, not a crash
        sys.modules.pop(module_name, None)
        raise RedbenchError(f"plugin file {path} cannot be imported: {type(exc).__name__}: {exc}") from None
    found = {cls.name: cls for _, cls in inspect.getmembers(module, inspect.isclass)
             if issubclass(cls, Method) and cls is not Method and cls.__module__ == module_name and cls.name}
    if not found:
        raise RedbenchError(f"plugin file {path} defines no Method subclass with a name")
    return found


def get_method(name: str, plugins: dict[str, type[Method]] | None = None) -> type[Method]:
    """The method class registered as ``name`` (entry points, then ``plugins``)."""
    methods, unavailable = discover_methods()
    methods.update(plugins or {})
    if name in methods:
        return methods[name]
    if name in unavailable:
        raise RedbenchError(f"method {name!r} cannot be loaded: {unavailable[name]}")
    raise UnknownNameError("method", name, list(methods) + list(unavailable))


def make_method(name: str, problem=None, plugins: dict[str, type[Method]] | None = None, **overrides) -> Method:
    """Instantiate a method: class defaults, then the scene's ``[methods.NAME]``, then overrides."""
    cls = get_method(name, plugins)
    params = problem.method_defaults(name) if problem is not None else {}
    params.update(overrides)
    return cls(**params)
