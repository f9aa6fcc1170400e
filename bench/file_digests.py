"""The files a plugin (a method or a robot) is made of, and one digest of their contents: what keys its cells
besides the suite's own code, so an edited plugin file is never answered from stale cells.

May import: the standard library only.
"""

from __future__ import annotations

import hashlib
import importlib.util
from collections.abc import Iterable
from pathlib import Path

MAX_TREE_FILES = 5000  # a package bigger than this is hashed by its first files (sorted) only


def tree_files(module_name: str) -> list[Path]:
    """The files of the top-level module holding ``module_name``: every file under its package's folders (but
    caches and bytecode), or the module's own file; found where the import system finds them (an editable
    install's real source, not the loader stub its distribution records)."""
    try:
        spec = importlib.util.find_spec(module_name.split(".")[0])
    except (ImportError, ValueError):
        return []
    if spec is None:
        return []
    if spec.submodule_search_locations:
        files = sorted(f for folder in spec.submodule_search_locations for f in Path(folder).rglob("*")
                       if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc")
        return files[:MAX_TREE_FILES]
    return [Path(spec.origin)] if spec.origin and Path(spec.origin).is_file() else []


def files_digest(files: Iterable[str | Path]) -> str:
    """sha256 (16 hex digits) over each existing file's name and content, in the order of their resolved paths
    (an edit, a file added or removed gives another digest; the checkout's location does not); "" for none."""
    paths = sorted({Path(f).resolve() for f in files if f and Path(f).is_file()})
    if not paths:
        return ""
    digest = hashlib.sha256()
    for path in paths:
        try:
            content = path.read_bytes()
        except OSError:
            content = b"<unreadable>"
        digest.update(path.name.encode() + b"\0" + hashlib.sha256(content).digest())
    return digest.hexdigest()[:16]
