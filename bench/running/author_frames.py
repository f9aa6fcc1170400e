"""Where in a plugin's own code an exception was raised: the frames of a traceback that lie in the plugin's
files (a file plugin's folder, with the helpers beside it; an installed plugin's package tree), as
``file:line in function``, so a method author's bug points at the author's line.

May import: ``redbench.file_digests``, ``redbench.method``.
"""

from __future__ import annotations

import inspect
import os
import traceback
from pathlib import Path

from redbench.file_digests import tree_files

BUILTIN_PREFIX = "redbench."
MAX_FRAMES = 3


def plugin_files(cls: type, plugin_paths: tuple[str, ...] = ()) -> tuple[set[Path], tuple[Path, ...]]:
    """``(files, folders)`` of a method class's own code: for a class from a plugin file, the file's folder
    (its helpers); for an installed plugin, its top-level package's tree; nothing for a built-in."""
    if cls.__module__.startswith(BUILTIN_PREFIX):
        return set(), ()
    try:
        source = Path(inspect.getsourcefile(cls) or "").resolve()
    except TypeError:
        return set(), ()
    if any(source == Path(p).resolve() for p in plugin_paths) or cls.__module__.startswith("redbench_plugin_"):
        return {source}, (source.parent,)
    return {f.resolve() for f in tree_files(cls.__module__)} | {source}, ()


def _shown(path: Path) -> str:
    try:
        return os.path.relpath(path) if path.is_relative_to(Path.cwd()) else str(path)
    except ValueError:
        return str(path)


def author_frames(exc: BaseException, cls: type | None, plugin_paths: tuple[str, ...] = ()) -> str:
    """The innermost :data:`MAX_FRAMES` frames of ``exc`` in the plugin's own code, innermost last
    (``my_method.py:42 in step; helper.py:7 in solve``); "" if none (a built-in, or raised in a library)."""
    if cls is None:
        return ""
    files, folders = plugin_files(cls, plugin_paths)
    if not files and not folders:
        return ""
    mine = []
    for frame in traceback.extract_tb(exc.__traceback__):
        path = Path(frame.filename).resolve()
        if path in files or any(path.is_relative_to(f) for f in folders):
            mine.append(f"{_shown(path)}:{frame.lineno} in {frame.name}")
    return "; ".join(mine[-MAX_FRAMES:])
