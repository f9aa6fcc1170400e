"""Names of scene-family instances: ``FAMILY#i`` (a family name or file, ``#``, an instance number)."""

from __future__ import annotations

import re

_INSTANCE = re.compile(r"^(?P<family>.+)#(?P<index>\d+)$")


def split_instance_name(name) -> tuple[str, int] | None:
    """``(FAMILY, i)`` for an instance name ``FAMILY#i``, else None."""
    match = _INSTANCE.match(str(name))
    return None if match is None else (match["family"], int(match["index"]))


def family_of(scene: str) -> str:
    """The family of an instance's scene name (``planar3r-near-path#17`` → ``planar3r-near-path``), or
    the scene name itself."""
    split = split_instance_name(scene)
    return scene if split is None else split[0]
