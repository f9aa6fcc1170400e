"""Robot–obstacle distances from coal through Pinocchio, ``d_min``, and their gradients.

For each collision pair (robot geometry 1, obstacle 2) coal gives the signed distance d,
the witness points p1, p2 and the unit normal n from 1 to 2 (world frame). Gradient:
``∂d/∂q = nᵀ (J_p2 − J_p1)`` with the point Jacobian of p on joint j
``J_p = J_j[:3] − skew(p − o_j) J_j[3:]`` (``LOCAL_WORLD_ALIGNED``); obstacles are fixed
(J_p2 = 0).

``d_min`` in the paper's sense ("centre"): the smallest, over criterion pairs, of
``d + r_obstacle`` (the obstacle's centre to the link for round obstacles, §3.2.1);
"surface": the smallest d. Its gradient is the closest criterion pair's (the minimum is not
smooth where the closest pair changes; this is the one-sided gradient of the active pair).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from redbench.problem.coal_state import pin_box_support_inflation

# before any distance of the process: boxes at their own size whatever ran first (coal_state)
pin_box_support_inflation()


class PairDistance(NamedTuple):
    """One robot–obstacle pair at a configuration (m, world frame)."""

    robot_geometry: str
    obstacle: str
    distance: float
    point_robot: np.ndarray
    point_obstacle: np.ndarray
    normal: np.ndarray


class DistanceReport(NamedTuple):
    """All pairs at q, with the paper's d_min and the plain clearance (m)."""

    pairs: tuple[PairDistance, ...]
    d_min: float
    d_min_pair: int
    clearance: float
    clearance_pair: int

    @property
    def collisions(self) -> int:
        """Number of pairs in contact or penetrating (d ≤ 0)."""
        return sum(p.distance <= 0.0 for p in self.pairs)


@dataclass
class DistanceModel:
    """What is needed to evaluate distances; shared, read-only. ``new_evaluator`` gives a
    private evaluator (own ``pin.Data`` and ``GeometryData``) for each user."""

    model: pin.Model
    geometry: pin.GeometryModel
    pair_obstacle: tuple[int, ...]
    pair_offsets: np.ndarray
    criterion_mask: np.ndarray
    dmin_mode: str
    obstacle_names: tuple[str, ...]

    def new_evaluator(self) -> DistanceEvaluator:
        return DistanceEvaluator(self)


class DistanceEvaluator:
    """Evaluates pair distances, ``d_min``, clearance and their gradients at q."""

    def __init__(self, dm: DistanceModel):
        self.dm = dm
        self.data = dm.model.createData()
        self.geom_data = pin.GeometryData(dm.geometry)
        self._q: bytes | None = None  # the configuration the cached results are for, as bytes
        offsets = dm.pair_offsets if dm.dmin_mode == "centre" else np.zeros(len(dm.pair_offsets))
        self._criterion_offsets = np.where(dm.criterion_mask, offsets, np.inf)
        # every pair in d_min with one offset: the closest pair gives d_min too
        self._uniform_criterion = bool(np.all(dm.criterion_mask)) and float(np.ptp(offsets)) == 0.0
        objects = dm.geometry.geometryObjects
        # per pair, the joints of its two geometries (read once: Pinocchio's accessors cost more than the algebra)
        self._pair_joints = [(objects[p.first].parentJoint, objects[p.second].parentJoint)
                             for p in dm.geometry.collisionPairs]
        self._n_pairs = len(dm.pair_obstacle)

    def _update(self, q: np.ndarray) -> None:
        key = np.asarray(q, dtype=float).tobytes()
        if key != self._q:
            pin.computeDistances(self.dm.model, self.data, self.dm.geometry, self.geom_data, q)
            self._q = key
            self._jacobians_at = None
            self._joint_jacobians = {}
            self._raw = np.fromiter((r.min_distance for r in self.geom_data.distanceResults), float, self._n_pairs)

    def raw_distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distance (m) of every pair, in pair order."""
        self._update(q)
        return self._raw.copy()

    def measure(self, q: np.ndarray, frame: int, out_point: np.ndarray,
                out_rotation: np.ndarray | None = None) -> tuple[float, float, int]:
        """One distance pass at q for the harness: ``(d_min, clearance, contacts)`` (m, m, pairs at
        d ≤ 0), the world position of ``frame`` into ``out_point`` (m) and, if given, its world
        orientation into ``out_rotation`` (3×3).

        ``computeDistances`` returns the closest pair; where every pair enters d_min with the same
        offset and that pair is clear, d_min, clearance and contacts follow from it alone, and the
        other results are not read (reading one through Python costs more than coal computing it)."""
        closest = pin.computeDistances(self.dm.model, self.data, self.dm.geometry, self.geom_data, q)
        self._q = None  # the cached state is no longer that of a known q
        placement = pin.updateFramePlacement(self.dm.model, self.data, frame)
        out_point[:] = placement.translation
        if out_rotation is not None:
            out_rotation[:] = placement.rotation
        if self._uniform_criterion:
            clearance = self.geom_data.distanceResults[closest].min_distance
            if clearance > 0.0:
                return clearance + self._criterion_offsets[closest], clearance, 0
        raw = np.fromiter((r.min_distance for r in self.geom_data.distanceResults), float, len(self._criterion_offsets))
        return float((raw + self._criterion_offsets).min()), float(raw.min()), int(np.count_nonzero(raw <= 0.0))

    def dmin_and_clearance(self, q: np.ndarray) -> tuple[float, float]:
        """``(d_min, clearance)`` (m) at q, as :meth:`measure` gives them without the contact count: where every
        pair enters d_min with the same offset both follow from the closest pair alone, in contact or not."""
        closest = pin.computeDistances(self.dm.model, self.data, self.dm.geometry, self.geom_data, q)
        self._q = None
        if self._uniform_criterion:
            clearance = self.geom_data.distanceResults[closest].min_distance
            return clearance + self._criterion_offsets[closest], clearance
        raw = np.fromiter((r.min_distance for r in self.geom_data.distanceResults), float, len(self._criterion_offsets))
        return float((raw + self._criterion_offsets).min()), float(raw.min())

    def criterion_distances(self, q: np.ndarray) -> np.ndarray:
        """Per pair, the distance that enters ``d_min`` (inf for pairs outside it)."""
        self._update(q)
        return self._raw + self._criterion_offsets

    def report(self, q: np.ndarray) -> DistanceReport:
        self._update(q)
        pairs = []
        for k, (pair, res) in enumerate(zip(self.dm.geometry.collisionPairs, self.geom_data.distanceResults)):
            pairs.append(PairDistance(
                self.dm.geometry.geometryObjects[pair.first].name,
                self.dm.obstacle_names[self.dm.pair_obstacle[k]],
                float(res.min_distance), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()),
                np.array(res.normal),
            ))
        raw = np.array([p.distance for p in pairs])
        crit = self.criterion_distances(q)
        i_dmin, i_clear = int(np.argmin(crit)), int(np.argmin(raw))
        return DistanceReport(tuple(pairs), float(crit[i_dmin]), i_dmin, float(raw[i_clear]), i_clear)

    def d_min(self, q: np.ndarray) -> float:
        """The paper's ``d_min`` (m) at q (or the plain clearance in "surface" mode)."""
        return float(np.min(self.criterion_distances(q)))

    def clearance(self, q: np.ndarray) -> float:
        """Smallest signed distance (m) over all pairs at q."""
        return float(np.min(self.raw_distances(q)))

    def pair_gradient(self, q: np.ndarray, k: int) -> np.ndarray:
        """``∂d_k/∂q`` (1 or m/rad per joint) of pair k at q: ``nᵀ(J_p2 − J_p1)`` with, per side,
        ``nᵀ J_p = nᵀ J_v + (r × n)ᵀ J_ω`` (``J_p = J_v − skew(r) J_ω``, r from the joint to the
        witness point), computed without forming ``J_p``."""
        self._update(q)
        if self._jacobians_at is None:
            pin.computeJointJacobians(self.dm.model, self.data, q)
            self._jacobians_at = True
        res = self.geom_data.distanceResults[k]
        normal = np.asarray(res.normal)
        first, second = self._pair_joints[k]
        robot_side = self._projected_point_jacobian(first, np.asarray(res.getNearestPoint1()), normal)
        if second == 0:  # an obstacle: fixed in the world
            return -robot_side
        return self._projected_point_jacobian(second, np.asarray(res.getNearestPoint2()), normal) - robot_side

    def _projected_point_jacobian(self, joint: int, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """``nᵀ J_p`` of the point on ``joint`` (zeros for the fixed world, joint 0)."""
        if joint == 0:
            return np.zeros(self.dm.model.nv)
        J = self._joint_jacobians.get(joint)
        if J is None:  # one per joint and configuration, shared by the pairs of its links
            J = self._joint_jacobians[joint] = pin.getJointJacobian(self.dm.model, self.data, joint,
                                                                    pin.LOCAL_WORLD_ALIGNED)
        rx, ry, rz = point - self.data.oMi[joint].translation
        nx, ny, nz = normal
        return normal @ J[:3] + np.array([ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx]) @ J[3:]

    def d_min_and_gradient(self, q: np.ndarray, cutoff: float = np.inf) -> tuple[float, np.ndarray]:
        """``d_min`` (m) and ``∂d_min/∂q``: the gradient of the closest criterion pair; where
        ``d_min > cutoff`` (m) the gradient is not computed and zeros are returned (a caller that only
        uses it below a threshold, as Eq. 5 below λ, skips the Jacobians)."""
        crit = self.criterion_distances(q)
        k = int(np.argmin(crit))
        if crit[k] > cutoff:
            return float(crit[k]), np.zeros(self.dm.model.nv)
        return float(crit[k]), self.pair_gradient(q, k)

    def all_gradients(self, q: np.ndarray) -> np.ndarray:
        """``∂d_k/∂q`` for every pair (n_pairs × nv)."""
        return np.array([self.pair_gradient(q, k) for k in range(len(self.dm.pair_obstacle))])
