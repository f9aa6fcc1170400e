"""Forward kinematics, task Jacobian, coal distances and Eq. 5 straight from Pinocchio and coal.

Pair gradient (obstacle fixed): ``∂d/∂q = −nᵀ J_p1``, ``J_p1 = J_v − skew(r) J_ω`` on the robot
geometry's joint, r from the joint origin to the witness point, so ``nᵀ J_p1 = nᵀ J_v + (r × n)ᵀ J_ω``
(``LOCAL_WORLD_ALIGNED``). Eq. 5: ``H_v = k_p (d_min − λ)²`` where ``d_min ≤ λ``, ``∇H_v =
2 k_p (d_min − λ) ∂d_min/∂q`` with the closest criterion pair's gradient.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

WORLD = pin.LOCAL_WORLD_ALIGNED
ROWS = {"xy": 2, "xyz": 3, "pose": 6}


class LeanArm:
    """Kinematics and distances of one :class:`~inputs.LeanInputs`, with private library data."""

    def __init__(self, inputs):
        self.model, self.data = inputs.model, inputs.model.createData()
        self.geometry = inputs.geometry
        self.geometry_data = pin.GeometryData(inputs.geometry)
        self.frame = inputs.frame
        self.pose = inputs.task_space == "pose"
        self.rows = ROWS[inputs.task_space]
        self.offsets = inputs.criterion_offsets
        objects = inputs.geometry.geometryObjects
        self.robot_joint = [objects[p.first].parentJoint for p in inputs.geometry.collisionPairs]
        self.n_pairs = len(self.robot_joint)
        self.k_p, self.lam = inputs.k_p, inputs.lam
        self.q_lower, self.q_upper = inputs.q_lower, inputs.q_upper

    def distances(self, q: np.ndarray) -> np.ndarray:
        """Signed distance (m) of every robot–obstacle pair at q."""
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return np.fromiter((r.min_distance for r in self.geometry_data.distanceResults), float, self.n_pairs)

    def pair_gradient(self, k: int) -> np.ndarray:
        """``∂d_k/∂q`` from the last distances and joint Jacobians (see the module docstring)."""
        result = self.geometry_data.distanceResults[k]
        joint = self.robot_joint[k]
        J = pin.getJointJacobian(self.model, self.data, joint, WORLD)
        rx, ry, rz = np.asarray(result.getNearestPoint1()) - self.data.oMi[joint].translation
        normal = np.asarray(result.normal)
        nx, ny, nz = normal
        return -(normal @ J[:3] + np.array([ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx]) @ J[3:])

    def criterion(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """``(H_v, ∇H_v)`` at q (Eq. 5)."""
        d = self.distances(q) + self.offsets
        k = int(np.argmin(d))
        if d[k] > self.lam:
            return 0.0, np.zeros(self.model.nv)
        pin.computeJointJacobians(self.model, self.data, q)
        return self.k_p * (d[k] - self.lam) ** 2, 2.0 * self.k_p * (d[k] - self.lam) * self.pair_gradient(k)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The task rows of the frame Jacobian (``LOCAL_WORLD_ALIGNED``)."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame, WORLD)[: self.rows]

    def error(self, target, q: np.ndarray) -> np.ndarray:
        """``target − x(q)``; for a pose ``[p_d − p; log3(R_d Rᵀ)]``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self.frame]
        if self.pose:
            rotation, position = target
            return np.concatenate([position - placement.translation, pin.log3(rotation @ placement.rotation.T)])
        return target - placement.translation[: self.rows]

    def difference(self, a, b) -> np.ndarray:
        """``b − a`` of two targets (the reference velocity times dt)."""
        if self.pose:
            return np.concatenate([b[1] - a[1], pin.log3(b[0] @ a[0].T)])
        return b - a

    def between(self, a, b, alpha: float):
        """The target ``alpha`` of the way from a to b: positions linearly, rotations along log3."""
        if self.pose:
            rotation = pin.exp3(alpha * pin.log3(b[0] @ a[0].T)) @ a[0]
            return rotation, a[1] + alpha * (b[1] - a[1])
        return a + alpha * (b - a)

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(q, self.q_lower), self.q_upper)
