"""A numeric self-motion manifold for robots without an analytic one.

With θs locked, the other joints q_o solve the square sub-problem ``x(q_o, θs) = target`` by
Levenberg–Marquardt from the previous configuration:
``Δq_o = (J_oᵀ J_o + μ I)⁻¹ J_oᵀ e`` with μ shrinking as the error falls, stopping at
``|e| ≤ tol`` (1e-12 m by default). Infeasible (q None) if it does not converge or leaves the
joint limits.
"""

from __future__ import annotations

import numpy as np

from redbench import ManifoldPoint, task_error


class NumericManifold:
    """``q = G(target, θs)`` by LM on the non-redundant joints, seeded with ``seed``."""

    def __init__(self, problem, tol: float = 1e-12, max_iterations: int = 100):
        self.problem = problem
        self.robot = problem.robot
        self.self_motion = problem.robot.self_motion_indices(problem.task_space)
        n = self.robot.nq
        self.others = tuple(i for i in range(n) if i not in self.self_motion)
        self.tol = tol
        self.max_iterations = max_iterations
        self.data = self.robot.model.createData()
        self.q_lower, self.q_upper = self.robot.q_lower, self.robot.q_upper
        if len(self.others) != self.robot.task_dim(problem.task_space):
            raise ValueError("the non-redundant joints must make a square sub-problem")

    def configuration(self, target, theta_s: np.ndarray, seed: np.ndarray) -> ManifoldPoint:
        q = np.array(seed, dtype=float)
        q[list(self.self_motion)] = theta_s
        if np.any(q < self.q_lower) or np.any(q > self.q_upper):
            return ManifoldPoint(None, False)
        others = list(self.others)
        mu = 1e-6
        err = task_error(self.problem, q, target, self.data)
        for _ in range(self.max_iterations):
            norm = np.linalg.norm(err)
            if norm <= self.tol:
                if np.all(q >= self.q_lower) and np.all(q <= self.q_upper):
                    return ManifoldPoint(q, True)
                return ManifoldPoint(None, False)
            J = self.robot.task_jacobian(q, self.problem.task_space, self.data)[:, others]
            step = np.linalg.solve(J.T @ J + mu * np.eye(len(others)), J.T @ err)
            trial = q.copy()
            trial[others] += step
            trial_err = task_error(self.problem, trial, target, self.data)
            if np.linalg.norm(trial_err) < norm:
                q, err = trial, trial_err
                mu = max(mu * 0.1, 1e-15)
            else:
                mu *= 10.0
                if mu > 1e6:
                    break
        return ManifoldPoint(None, False)
