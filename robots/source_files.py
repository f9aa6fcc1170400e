"""The mesh files a robot's collision geometry was read from: with its model file and, for a plugin, its
package (``redbench.file_digests``), what keys the cells of a robot from outside the suite.

May import: nothing of the suite.
"""

from __future__ import annotations

from pathlib import Path


def mesh_files(geometry) -> list[str]:
    """The mesh files a Pinocchio geometry model was read from (``meshPath`` of each object that has one)."""
    return sorted({str(g.meshPath) for g in geometry.geometryObjects if getattr(g, "meshPath", "")
                   and Path(str(g.meshPath)).is_file()})
