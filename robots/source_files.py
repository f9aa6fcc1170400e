"""The files a robot is built from beyond the suite's own code, and one digest of their contents: a robot
named inline (its URDF or MJCF, the meshes it references), a robot plugin (its package's files, editable installs
included: the source the import system finds, not the distribution's record of a loader stub). A changed file
gives the robot's cells new keys, so an edited robot is never answered from stale cells.

May import: the standard library and pinocchio.
"""

from __future__ import annotations

import hashlib
import importlib.util
from collections.abc import Iterable
from pathlib import Path

MAX_PACKAGE_FILES = 5000  # a plugin package bigger than this is hashed by its first files (sorted) only


def mesh_files(geometry) -> list[str]:
    """The mesh files a Pinocchio geometry model was read from (``meshPath`` of each object that has one)."""
    return sorted({str(g.meshPath) for g in geometry.geometryObjects if getattr(g, "meshPath", "")
                   and Path(str(g.meshPath)).is_file()})


def module_files(module: str) -> list[str]:
    """The files of the top-level package holding ``module`` (every file under its folder but caches), or the
    module's own file if it is a top-level module; where the import system finds them (an editable install's
    real source)."""
    top = module.split(".")[0]
    spec = importlib.util.find_spec(top)
    if spec is None:
        return []
    if spec.submodule_search_locations:
        files = []
        for folder in spec.submodule_search_locations:
            files += [str(p) for p in sorted(Path(folder).rglob("*"))
                      if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"]
        return files[:MAX_PACKAGE_FILES]
    return [spec.origin] if spec.origin and Path(spec.origin).is_file() else []


def files_digest(files: Iterable[str]) -> str:
    """sha256 (16 hex digits) of each existing file's name and content, in sorted order; "" for no file."""
    paths = sorted({str(Path(f).resolve()) for f in files if f and Path(f).is_file()})
    if not paths:
        return ""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(Path(path).name.encode() + b"\0" + hashlib.sha256(Path(path).read_bytes()).digest())
    return digest.hexdigest()[:16]
