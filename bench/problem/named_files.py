"""Input files named by a short name (``paper-s1``) in a folder, or given by path."""

from __future__ import annotations

from pathlib import Path

from redbench.errors import InputFileError, UnknownNameError


def toml_names(directory: Path) -> list[str]:
    """Names (file stems) of the ``*.toml`` files in ``directory``, sorted."""
    return sorted(p.stem for p in directory.glob("*.toml"))


def resolve_named_file(name_or_path: str | Path, directory: Path, kind: str,
                       error: type[InputFileError]) -> Path:
    """``directory/NAME.toml`` for a name, or the path itself for something that looks like a
    path; an unknown name lists the known ones, a missing path raises ``error``."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise error(candidate, None, f"no such {kind} file")
        return candidate
    path = directory / f"{name_or_path}.toml"
    if not path.is_file():
        raise UnknownNameError(kind, str(name_or_path), toml_names(directory))
    return path
