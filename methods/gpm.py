"""The gradient projection method (GPM) and its relatives (paper §1, §5).

All integrate ``q̇`` with forward Euler at the method's sampling period dt:
``q_{k+1} = q_k + q̇ dt``, with the reference task velocity ``ẋ = (x_{k+1} − x_k)/dt`` from
consecutive path samples.

* ``gpm`` (Liégeois): ``q̇ = J⁺(ẋ + K e) + k N ∇H_v``, ``J⁺ = Jᵀ(JJᵀ)⁻¹``, ``N = I − J⁺J``,
  ``e = x_k − x(q_k)``. K = 0 is the paper's open loop (error accumulates); K > 0 is CLIK
  (keep K·dt ≤ 1). k < 0 descends H_v.
* ``gpm-adaptive`` (WU, Eq. 1): ``k = ψ ‖J⁺ẋ‖ / ‖N∇H_v‖``, ψ in [−1, −0.2], so the
  null-space speed is |ψ| times the task speed. Where ``‖N∇H_v‖ ≤ 1e-12`` (per rad; this
  includes ∇H_v = 0, d_min > λ) the term is dropped (k = 0); where ẋ = 0, k = 0.
* ``gpm-improved`` (Ref. 4): one adaptive-k GPM step, then Newton corrections
  ``q ← q + J⁺ e`` with the pose error e fed back, until ``‖e‖ ≤ tol`` (0.1 mm by default);
  reaching the iteration cap is a failure.
"""

from __future__ import annotations

import numpy as np

from redbench import (
    PERIOD_PARAM,
    MethodFailure,
    Param,
    VelocityMethod,
    criterion_gradient,
    right_pseudo_inverse,
    task_difference,
    task_error,
)

NULL_EPS = 1e-12

class _GPMBase(VelocityMethod):
    def reset(self, problem, q0: np.ndarray) -> None:
        super().reset(problem, q0)
        self.last_null_term = np.zeros(self.robot.nq)
        self.last_task_term = np.zeros(self.robot.nq)
        self.eye = np.eye(self.robot.nq)
        self.task_space = problem.task_space

    def null_gain(self, task_term: np.ndarray, projected: np.ndarray) -> float:
        raise NotImplementedError

    def gpm_velocity(self, target, dt: float, feedback: float = 0.0) -> np.ndarray:
        """``q̇ = J⁺(ẋ + K e) + k N ∇H_v`` at the current q, ``N = I − J⁺J``."""
        J = self.robot.task_jacobian(self.q, self.task_space, self.data)
        J_pinv = right_pseudo_inverse(J)
        xdot = task_difference(self.problem, self.previous_target, target) / dt
        if feedback:
            xdot = xdot + feedback * task_error(self.problem, self.q, self.previous_target, self.data)
        task_term = J_pinv @ xdot
        _, grad_h = criterion_gradient(self.problem, self.evaluator, self.q)
        projected = (self.eye - J_pinv @ J) @ grad_h
        k = self.null_gain(task_term, projected)
        self.last_task_term = task_term
        self.last_null_term = k * projected
        return task_term + self.last_null_term

    def step(self, target, t: float, dt: float) -> np.ndarray:
        return self.advance(target, dt, self.p["feedback"]).copy()

    def advance(self, target, dt: float, feedback: float = 0.0) -> np.ndarray:
        qdot = self.gpm_velocity(target, dt, feedback)
        self.q = self.clip(self.q + qdot * dt)
        self.previous_target = target
        return self.q


class ClassicGPM(_GPMBase):
    name = "gpm"
    summary = "gradient projection (Liégeois), open loop or CLIK"
    params = (
        Param("k", float, -5e-4, "rad²/s per unit of H (≤ 0 descends H_v)", "null-space gain"),
        Param("feedback", float, 0.0, "1/s", "CLIK gain K on the task error (0: open loop, as the paper)",
              low=0.0),
        PERIOD_PARAM,
    )

    def null_gain(self, task_term, projected) -> float:
        return self.p["k"]


class AdaptiveGPM(_GPMBase):
    name = "gpm-adaptive"
    summary = "GPM with WU's adaptive k (Eq. 1)"
    params = (
        Param("psi", float, -1.0, "", "adjustment coefficient ψ of Eq. 1", low=-1.0, high=-0.2),
        Param("feedback", float, 0.0, "1/s", "CLIK gain K on the task error (0: open loop)", low=0.0),
        PERIOD_PARAM,
    )

    def null_gain(self, task_term: np.ndarray, projected: np.ndarray) -> float:
        """Eq. 1: ``k = ψ ‖J⁺ẋ‖ / ‖N∇H‖``; 0 where ``‖N∇H‖`` vanishes (see module doc)."""
        norm = float(np.linalg.norm(projected))
        if norm <= NULL_EPS:
            return 0.0
        return self.p["psi"] * float(np.linalg.norm(task_term)) / norm


class ImprovedGPM(AdaptiveGPM):
    name = "gpm-improved"
    summary = "improved GPM (Ref. 4): adaptive-k GPM step, then error-feedback iterations to a tolerance"
    params = (
        Param("psi", float, -1.0, "", "adjustment coefficient ψ of Eq. 1", low=-1.0, high=-0.2),
        Param("tolerance", float, 1e-4, "m", "end-point precision per sample (0.1 mm in §5)", low=1e-14),
        Param("max_iterations", int, 50, "", "iteration cap per sample (reaching it fails the run)", low=1),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        super().reset(problem, q0)
        self.corrections = 0  # J⁺e iterations over the run
        self.samples_corrected = 0

    def diagnostics(self) -> dict[str, float]:
        """The corrections it made: whether the "improved" part ran at all (claim 6)."""
        return {"corrections": self.corrections, "samples_corrected": self.samples_corrected}

    def step(self, target, t: float, dt: float) -> np.ndarray:
        self.advance(target, dt)
        self.iterations = 0
        tolerance = self.p["tolerance"]
        for _ in range(self.p["max_iterations"]):
            err = task_error(self.problem, self.q, target, self.data)
            if np.linalg.norm(err) <= tolerance:
                self.samples_corrected += self.iterations > 0
                return self.q.copy()
            J = self.robot.task_jacobian(self.q, self.task_space, self.data)
            self.q = self.clip(self.q + right_pseudo_inverse(J) @ err)
            self.iterations += 1
            self.corrections += 1
        err = np.linalg.norm(task_error(self.problem, self.q, target, self.data))
        if err <= self.p["tolerance"]:
            self.samples_corrected += 1
            return self.q.copy()
        raise MethodFailure(f"improved GPM: end-point error {err:.3g} m above tolerance {self.p['tolerance']:.3g} m "
                            f"after {self.p['max_iterations']} iterations at t = {t:.4g} s")
