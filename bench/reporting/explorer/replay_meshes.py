"""The visual meshes the explorer's 3-D replay draws a robot with: its model file's ``<visual>`` geometry on
the robot's own joints (``redbench.robots.visual``), every triangle of it, packed for the page.

A mesh is drawn whole (no decimation: quadric edge collapse moved the UR5's meshes by up to 0.13 m). Its
vertices go to the page quantised to 16 bits per axis over the mesh's bounding box [lo, hi] (in the geometry's
own frame, m):

    ``u = round((v − lo) / (hi − lo) · 65535)``,  drawn at ``lo + u · (hi − lo) / 65535``,

so a drawn vertex is within ``(hi − lo) / 131070`` of coal's on each axis (3 µm for a 0.4 m link). Triangles
go as uint16 indices where the mesh has at most 65 536 vertices, else uint32. Both are little-endian, base64.
It is drawn, never measured: every distance of the suite is coal's on the collision model.

Each robot's meshes are read once per site (``VisualMeshes``), into ``data/visual/<id>.js``; a scene's replay
model names that file's id.
"""

from __future__ import annotations

import base64
import hashlib
import re
from pathlib import Path

import numpy as np

from redbench.reporting.explorer.replay_model import geometry_shape, placement

QUANTA = 65535  # steps per axis of a mesh's bounding box


def mesh_arrays(geometry) -> tuple[np.ndarray, np.ndarray]:
    """A coal BVH mesh's vertices (V × 3, m, in its geometry frame, Pinocchio's mesh scale applied) and
    triangles (T × 3 vertex indices)."""
    vertices = np.asarray(geometry.vertices(), float).reshape(-1, 3)
    triangles = np.array([[t[0], t[1], t[2]] for t in (geometry.tri_indices(i) for i in range(geometry.num_tris))],
                         dtype=np.int64).reshape(-1, 3)
    return vertices, triangles


def packed_mesh(vertices: np.ndarray, triangles: np.ndarray) -> dict:
    """The page's form of a mesh (module docstring): ``lo``, ``hi`` (3 each, m), ``positions`` (uint16 × 3V),
    ``indices`` (uint16 or uint32 × 3T, ``index_bytes`` 2 or 4), ``triangles``."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    quantised = np.round((vertices - lo) / span * QUANTA)
    wide = len(vertices) > 65536
    return {"lo": lo.tolist(), "hi": (lo + span).tolist(), "positions": _b64(quantised, "<u2"),
            "indices": _b64(triangles, "<u4" if wide else "<u2"), "index_bytes": 4 if wide else 2,
            "triangles": len(triangles)}


def _b64(array: np.ndarray, dtype: str) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def robot_visual(robot) -> dict | None:
    """The page's description of ``robot``'s visual geometry: ``geometries`` (name, joint, placement, colour
    RGBA, and ``mesh`` (an index into ``meshes``) or ``shape``), ``meshes`` (``packed_mesh``), ``source`` and
    ``left_out``; None where the robot has none."""
    from redbench.robots.visual import visual_model

    visual = visual_model(robot)
    if visual is None:
        return None
    geometries, meshes = [], []
    for g in visual.geometry.geometryObjects:
        entry = {"name": g.name, "joint": int(g.parentJoint), "placement": placement(g.placement),
                 "color": [float(c) for c in g.meshColor]}
        shape = geometry_shape(g.geometry)
        if shape is not None:
            entry["shape"] = shape
        elif hasattr(g.geometry, "num_tris"):
            entry["mesh"] = len(meshes)
            meshes.append(packed_mesh(*mesh_arrays(g.geometry)))
        else:
            continue
        geometries.append(entry)
    return {"geometries": geometries, "meshes": meshes, "source": "/".join(Path(visual.source).parts[-3:]),
            "left_out": visual.left_out}


class VisualMeshes:
    """The visual meshes of a site's robots, each robot's read once: :meth:`id_of` gives a robot's file id (or
    None), :meth:`reason_of` why a robot's file could not be read (or None), :attr:`files` the payloads by id."""

    def __init__(self) -> None:
        self.files: dict[str, dict] = {}
        self._ids: dict[tuple, str | None] = {}
        self._reasons: dict[tuple, str] = {}

    @staticmethod
    def _identity(robot) -> tuple:
        from redbench.robots.visual import visual_source_of

        return robot.name, visual_source_of(robot), getattr(robot, "origin", ""), robot.model.nq

    def id_of(self, robot) -> str | None:
        identity = self._identity(robot)
        if identity not in self._ids:
            try:
                payload = robot_visual(robot)
            except (ValueError, RuntimeError, OSError) as exc:  # Pinocchio's: a mesh not found, a file not parsed
                payload = None
                self._reasons[identity] = f"{identity[1]}: {str(exc).splitlines()[0]}"
            digest = hashlib.sha256(repr(identity).encode()).hexdigest()[:12]
            file_id = None if payload is None else f"{re.sub(r'[^A-Za-z0-9_.-]', '_', robot.name)}-{digest}"
            if file_id:
                self.files[file_id] = payload
            self._ids[identity] = file_id
        return self._ids[identity]

    def reason_of(self, robot) -> str | None:
        """Why ``robot``'s visual meshes are not drawn where its file could not be read (after :meth:`id_of`)."""
        return self._reasons.get(self._identity(robot))
