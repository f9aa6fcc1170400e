"""Helpers for velocity-level methods (SI units), public as ``redbench.<name>``.

Use them in a method that integrates a joint velocity ``q̇`` from the reference task velocity
``ẋ = (x_{k+1} − x_k)/dt``: ``task_difference`` gives ``ẋ dt`` for any task space (including the
``pose`` task's SE(3) targets), ``task_error`` the tracking error for feedback,
``right_pseudo_inverse`` and ``null_projector`` the GPM's ``J⁺`` and ``N``, ``criterion_gradient``
the paper's ``H_v`` and ``∇H_v`` (Eq. 5), ``clip_to_limits`` the joint position limits.
:class:`VelocityMethod` keeps the state such a method needs.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench.errors import MethodFailure
from redbench.method.interface import Method

__all__ = ["VelocityMethod", "clip_to_limits", "criterion_gradient", "interpolate_target", "null_projector",
           "right_pseudo_inverse", "task_difference", "task_error"]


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


def interpolate_target(problem, a, b, alpha: float):
    """The target a fraction ``alpha`` of the way from ``a`` to ``b``, consistent with
    ``task_difference``: positions linearly, a ``pose`` target's rotation by
    ``exp3(alpha · log3(R_b R_aᵀ)) R_a`` (for sub-stepping a sample at a finer internal period)."""
    if problem.task_space == "pose":
        rotation = pin.exp3(alpha * pin.log3(b.rotation @ a.rotation.T)) @ a.rotation
        return pin.SE3(rotation, a.translation + alpha * (b.translation - a.translation))
    return np.asarray(a) + alpha * (np.asarray(b) - np.asarray(a))


def clip_to_limits(robot, q: np.ndarray) -> np.ndarray:
    """q clipped to the joint position limits ``[robot.q_lower, robot.q_upper]`` (rad, m)."""
    return np.minimum(np.maximum(q, robot.q_lower), robot.q_upper)


def criterion_gradient(problem, evaluator, q: np.ndarray) -> tuple[float, np.ndarray]:
    """``(H_v, ∇H_v)`` at q: Eq. 5, ``H_v = k_p (d_min − λ)²`` where ``d_min ≤ λ`` (else 0) and
    ``∇H_v = 2 k_p (d_min − λ) ∂d_min/∂q`` with the closest criterion pair's gradient (per rad or
    m). ``evaluator`` is the method's own ``problem.distances()``."""
    d, grad_d = evaluator.d_min_and_gradient(q, cutoff=problem.criterion.lam)  # ∇H_v = 0 above λ
    return problem.criterion.value(d), problem.criterion.gradient(d, grad_d)


class VelocityMethod(Method):
    """Base of the velocity-level methods. ``reset`` sets:

    * ``self.problem``, ``self.robot``: what the method was handed;
    * ``self.evaluator``: a private distance evaluator (``problem.distances()``);
    * ``self.data``: private Pinocchio data for FK and Jacobians;
    * ``self.q``: the current configuration (a float copy of q0);
    * ``self.q_lower``, ``self.q_upper``, ``self.v_max``: the robot's joint limits as arrays, read once
      (``clip`` clips to them);
    * ``self.previous_target``: the target at the path's start, so the first
      ``task_difference(problem, self.previous_target, target) / dt`` is the first ``ẋ``.

    A subclass implements ``step``, updates ``self.q`` and ``self.previous_target`` and returns
    a copy of ``self.q``.
    """

    def reset(self, problem, q0: np.ndarray) -> None:
        self.problem = problem
        self.robot = problem.robot
        self.evaluator = problem.distances()
        self.data = self.robot.model.createData()
        self.q = np.array(q0, dtype=float)
        self.q_lower, self.q_upper, self.v_max = self.robot.q_lower, self.robot.q_upper, self.robot.v_max
        self.previous_target = problem.target(problem.path.start)

    def clip(self, q: np.ndarray) -> np.ndarray:
        """q clipped to the joint position limits (rad, m): :func:`clip_to_limits` on the limits read at reset."""
        return np.minimum(np.maximum(q, self.q_lower), self.q_upper)
