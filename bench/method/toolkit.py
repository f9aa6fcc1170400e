"""Helpers shared by the velocity-level methods (SI units)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench.errors import MethodFailure
from redbench.method.interface import Method


def right_pseudo_inverse(J: np.ndarray) -> np.ndarray:
    """``J⁺ = Jᵀ (J Jᵀ)⁻¹`` (exact; raises MethodFailure at a singularity)."""
    JJt = J @ J.T
    try:
        return np.linalg.solve(JJt, J).T
    except np.linalg.LinAlgError:
        raise MethodFailure("singular Jacobian: J Jᵀ is not invertible") from None


def null_projector(J: np.ndarray, J_pinv: np.ndarray) -> np.ndarray:
    """``N = I − J⁺ J``, the orthogonal projector onto J's null space."""
    return np.eye(J.shape[1]) - J_pinv @ J


def task_error(problem, q: np.ndarray, target, data: pin.Data | None = None) -> np.ndarray:
    """``target − x(q)`` in the task space: a position difference (m) for ``xy``/``xyz``; for
    ``pose`` ``[p_d − p; log3(R_d Rᵀ)]`` (m, rad), world frame."""
    value = problem.robot.task_value(q, problem.task_space, data)
    if problem.task_space == "pose":
        return np.concatenate([target.translation - value.translation,
                               pin.log3(target.rotation @ value.rotation.T)])
    return np.asarray(target) - value


def task_difference(problem, a, b) -> np.ndarray:
    """``b − a`` for two targets: the reference task velocity times dt."""
    if problem.task_space == "pose":
        return np.concatenate([b.translation - a.translation, pin.log3(b.rotation @ a.rotation.T)])
    return np.asarray(b) - np.asarray(a)


def clip_to_limits(robot, q: np.ndarray) -> np.ndarray:
    """q clipped to the joint position limits."""
    return np.minimum(np.maximum(q, robot.q_lower), robot.q_upper)


def criterion_gradient(problem, evaluator, q: np.ndarray) -> tuple[float, np.ndarray]:
    """``(H_v, ∇H_v)`` at q (Eq. 5 with the closest criterion pair's gradient)."""
    d, grad_d = evaluator.d_min_and_gradient(q)
    return problem.criterion.value(d), problem.criterion.gradient(d, grad_d)


class VelocityMethod(Method):
    """Base of the velocity-level methods: keeps q, the previous target (for
    ``ẋ = (x_{k+1} − x_k)/dt``), a private distance evaluator and Pinocchio data."""

    def reset(self, problem, q0: np.ndarray) -> None:
        self.problem = problem
        self.robot = problem.robot
        self.evaluator = problem.distances()
        self.data = self.robot.model.createData()
        self.q = np.array(q0, dtype=float)
        self.previous_target = problem.target(problem.path.start)
