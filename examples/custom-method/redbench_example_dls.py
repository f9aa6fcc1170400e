"""Damped least squares with error feedback, forward Euler at the sampling period dt:
q̇ = Jᵀ(JJᵀ + λ²I)⁻¹(ẋ + K e), ẋ = (x_{k+1} − x_k)/dt, e = x_k − x(q_k), q_{k+1} = q_k + q̇ dt."""

import numpy as np

from redbench import PERIOD_PARAM, Param, VelocityMethod, clip_to_limits, task_difference, task_error


class DampedLeastSquares(VelocityMethod):
    name = "example-dls"
    summary = "damped least squares with error feedback, no null-space term (README example)"
    params = (
        Param("damping", float, 1e-3, "m", "damping λ", low=0.0),
        Param("feedback", float, 10.0, "1/s", "gain K on the task error", low=0.0),
        PERIOD_PARAM,  # lets a matrix set `period`: the harness then steps the method at that period
    )

    def step(self, target, t, dt):
        problem, robot = self.problem, self.robot
        J = robot.task_jacobian(self.q, problem.task_space, self.data)
        xdot = task_difference(problem, self.previous_target, target) / dt
        e = task_error(problem, self.q, self.previous_target, self.data)
        v = xdot + self.p["feedback"] * e
        qdot = J.T @ np.linalg.solve(J @ J.T + self.p["damping"] ** 2 * np.eye(len(v)), v)
        self.q = clip_to_limits(robot, self.q + qdot * dt)
        self.previous_target = target
        return self.q.copy()
