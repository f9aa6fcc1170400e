"""A capsule fitted to a collision mesh's vertices, by the rule the UR5's capsules were fitted with.

For vertices ``v_i`` (m, in the link's frame): the axis ``u`` is their principal axis (the largest singular
vector of the centred vertices); with ``t_i = v_i · u`` and the perpendicular parts ``w_i = v_i − t_i u``, the
axis passes through the centre of the perpendicular parts' bounding box ``c``, ``ρ_i = |w_i − c|``. For a radius
``r ≥ max ρ_i`` the shortest segment along the axis that keeps every vertex inside runs from
``[a, b]``: vertex i is inside iff ``a ≤ t_i + √(r² − ρ_i²)`` and
``b ≥ t_i − √(r² − ρ_i²)``, so ``a = min_i (t_i + √(r² − ρ_i²))``, ``b = max_i (t_i − √(r² − ρ_i²))`` (a sphere
where b < a). The radius is the one of least volume ``π r² (b − a)⁺ + 4/3 π r³`` (a bounded scalar search,
``scipy.optimize.minimize_scalar``); ``margin`` (m) is added to it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from redbench.robots.base import segment_capsule


class Capsule(NamedTuple):
    """A capsule: the axis segment ``start`` → ``end`` (m, in the mesh's frame) and its ``radius`` (m)."""

    start: np.ndarray
    end: np.ndarray
    radius: float


def _segment(t: np.ndarray, rho: np.ndarray, r: float) -> tuple[float, float]:
    reach = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
    a, b = float(np.min(t + reach)), float(np.max(t - reach))
    return (a, b) if b >= a else (0.5 * (a + b), 0.5 * (a + b))


def fit_capsule(vertices: np.ndarray, margin: float = 0.0) -> Capsule:
    """The least-volume capsule along the vertices' principal axis that holds every vertex (module
    docstring), its radius grown by ``margin``."""
    from scipy.optimize import minimize_scalar

    v = np.asarray(vertices, float).reshape(-1, 3)
    centre = v.mean(axis=0)
    axis = np.linalg.svd(v - centre, full_matrices=False)[2][0]
    t = (v - centre) @ axis
    perpendicular = (v - centre) - np.outer(t, axis)
    box_centre = 0.5 * (perpendicular.min(axis=0) + perpendicular.max(axis=0))
    box_centre -= (box_centre @ axis) * axis
    rho = np.linalg.norm(perpendicular - box_centre, axis=1)
    smallest = float(rho.max())
    largest = smallest + 0.5 * float(t.max() - t.min()) + 1e-12

    def volume(r: float) -> float:
        a, b = _segment(t, rho, r)
        return np.pi * r * r * (b - a) + 4.0 / 3.0 * np.pi * r**3

    r = float(minimize_scalar(volume, bounds=(smallest, largest), method="bounded",
                              options={"xatol": 1e-9}).x) if largest > smallest else smallest
    a, b = _segment(t, rho, r)
    origin = centre + box_centre
    return Capsule(origin + a * axis, origin + b * axis, r + margin)


def capsules_from_meshes(model: pin.Model, geometry: pin.GeometryModel, margin: float) -> pin.GeometryModel:
    """Every mesh of ``geometry`` (a coal BVH model) as its :func:`fit_capsule` (vertices in the parent joint's
    frame, radius grown by ``margin``, m) on the same joint; primitive shapes (box, sphere, cylinder, capsule)
    kept as they are."""
    out = pin.GeometryModel()
    for g in geometry.geometryObjects:
        if hasattr(g.geometry, "vertices"):
            vertices = np.array(g.geometry.vertices())
            if len(vertices) < 2:
                continue
            in_joint = (g.placement.rotation @ vertices.T).T + g.placement.translation
            capsule = fit_capsule(in_joint, margin)
            out.addGeometryObject(segment_capsule(g.name, model, model.names[g.parentJoint], capsule.start,
                                                  capsule.end, capsule.radius))
        else:
            out.addGeometryObject(g.copy())
    return out
