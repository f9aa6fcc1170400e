"""The built-in methods' algorithms written lean: each step as directly as Pinocchio, coal, numpy and
qpsolvers allow, on :class:`~inputs.LeanInputs` only.

A floor steps like a method: ``reset(inputs)``, then ``step(target, dt)`` per sample, returning q.
``redbench perf`` checks that its trajectory equals its method's to 1e-9 before timing it.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pinocchio as pin
import qpsolvers

from redbench.perf.lean.closed_forms import (
    NumericLM,
    PandaPose,
    Planar3R,
    UR5Rail,
    branch_by_solving,
    jacobian_null_vector,
    pose_of,
)
from redbench.perf.lean.kinematics import LeanArm

GRADIENT_EPS = 1e-12  # relative: a self-motion derivative below this is rounding noise
MAX_HALVINGS = 30
BISECTION_TOL = 1e-10


def closed_form(inputs):
    """The floor's closed-form manifold of a 1-D self-motion, or None (the numeric one is used)."""
    if len(inputs.self_motion) != 1:
        return None
    if inputs.robot == "planar3r" and inputs.task_space == "xy":
        return Planar3R(inputs.model, inputs.frame)
    if inputs.robot == "panda" and inputs.task_space == "pose":
        return PandaPose(inputs.q_lower, inputs.q_upper)
    if inputs.robot == "ur5-rail" and inputs.task_space == "pose":
        return UR5Rail(inputs.model, inputs.q_lower, inputs.q_upper)
    return None


def nearest_feasible(feasible, theta: float, fallback: float, low: float, high: float) -> float | None:
    """The feasible θs nearest to an infeasible theta: bisection towards it from a feasible fallback,
    else probes at ``theta ± 1e-6·2^i`` and bisection back; to 1e-10 of the feasible set's boundary."""
    def bisect(inside: float, outside: float) -> float:
        while abs(outside - inside) > BISECTION_TOL:
            mid = 0.5 * (inside + outside)
            if feasible(mid):
                inside = mid
            else:
                outside = mid
        return inside

    if fallback != theta and feasible(fallback):
        return bisect(fallback, theta)
    previous = {-1.0: theta, 1.0: theta}
    for i in range(40):
        h = 1e-6 * 2.0**i
        for side in (-1.0, 1.0):
            x = min(max(theta + side * h, low), high)
            if x != previous[side] and feasible(x):
                return bisect(x, previous[side])
            previous[side] = x
        if previous[-1.0] == low and previous[1.0] == high:
            break
    return None


class StepwiseFloor:
    """Paper §2: track with θs locked (``q = G(target, θs)``), then ``θs ← θs − k H_v ∇/|∇|`` (r = 1,
    Eq. 2) or ``− k H_v sgn`` per component (Eq. 3), ``dH_v/dθs = Tᵀ∇H_v`` with the closed-form or
    Jacobian tangent; an infeasible θs is clipped into the closed-form interval (then halved), moved to
    the end of its feasible piece (searched manifolds), or halved towards the last feasible θs."""

    family = "stepwise"

    def __init__(self, k: float, rule: str = "auto", manifold: str = "auto"):
        self.k, self.rule_name, self.manifold_name = k, rule, manifold

    def reset(self, inputs) -> None:
        self.arm = arm = LeanArm(inputs)
        self.s = list(inputs.self_motion)
        self.o = [i for i in range(arm.model.nq) if i not in self.s]
        self.closed = None if self.manifold_name == "numeric" else closed_form(inputs)
        self.numeric = NumericLM(arm, inputs.self_motion) if self.closed is None else None
        self.q = np.array(inputs.q0, float)
        if isinstance(self.closed, Planar3R):
            self.branch = self.closed.branch_of(self.q)
        elif self.closed is not None:
            self.branch = branch_by_solving(self.closed, self.q, pose_of(arm.model, arm.data, arm.frame, self.q),
                                            self.s[0])
        rule = self.rule_name
        self.eq2 = (len(self.s) == 1) if rule == "auto" else rule == "eq2"
        self.searched = self.closed is None or not isinstance(self.closed, Planar3R)
        s = self.s[0]
        self.bounds = (float(inputs.q_lower[s]), float(inputs.q_upper[s]))

    def _on(self, target, theta) -> np.ndarray | None:
        if self.closed is not None:
            q = self.closed.solve(target, float(theta[0]), self.branch, self.q)
            return None if q is None else np.array(q)
        return self.numeric.solve(target, theta, self.q)

    def _feasible(self, target, theta: np.ndarray, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = self._on(target, theta)
        if q is not None and (self.searched or theta is fallback
                              or self.closed.segment_feasible(target, float(fallback[0]), float(theta[0]))):
            return theta, q
        if len(self.s) == 1 and self.searched:
            found = nearest_feasible(lambda x: self._on(target, np.array([x])) is not None, float(theta[0]),
                                     float(fallback[0]), *self.bounds)
            if found is None:
                raise RuntimeError("target out of reach")
            return np.array([found]), self._on(target, np.array([found]))
        theta = np.array(theta, float)
        if len(self.s) == 1:
            interval = self.closed.interval(target, float(fallback[0]))
            if interval is None:
                raise RuntimeError("target out of reach")
            theta[0] = min(max(theta[0], interval[0] + 1e-12), interval[1] - 1e-12)
        for _ in range(MAX_HALVINGS):
            q = self._on(target, theta)
            if q is not None:
                return theta, q
            theta = fallback + 0.5 * (theta - fallback)
        q = self._on(target, fallback)
        if q is None:
            raise RuntimeError("no feasible configuration")
        return np.array(fallback, float), q

    def _derivative(self, q: np.ndarray, grad: np.ndarray) -> np.ndarray:
        if self.closed is not None:
            if isinstance(self.closed, Planar3R):
                tangent = self.closed.tangent(q)
            else:
                J = self.arm.jacobian(q)
                tangent = jacobian_null_vector(J, self.s[0])
            if tangent is None:
                return np.zeros(1)
            dh = float(tangent @ grad)
            return np.array([0.0 if abs(dh) <= GRADIENT_EPS * float(np.abs(tangent) @ np.abs(grad)) else dh])
        J = self.arm.jacobian(q)
        J_o, J_s = J[:, self.o], J[:, self.s]
        try:
            dq_o = -np.linalg.solve(J_o, J_s)
        except np.linalg.LinAlgError:
            return np.zeros(len(self.s))
        if not np.all(np.isfinite(dq_o)) or np.linalg.cond(J_o) > 1e10:
            return np.zeros(len(self.s))
        scale = np.abs(grad[self.s]) + np.abs(dq_o).T @ np.abs(grad[self.o])
        dh = grad[self.s] + dq_o.T @ grad[self.o]
        return np.where(np.abs(dh) <= GRADIENT_EPS * float(np.max(scale)), 0.0, dh)

    def step(self, target, dt: float) -> np.ndarray:
        theta = self.q[self.s].copy()
        theta, q = self._feasible(target, theta, theta)
        self.q = q
        h, grad = self.arm.criterion(q)
        if h > 0.0:
            dh = self._derivative(q, grad)
            norm = float(np.linalg.norm(dh))
            if norm > 0.0:
                direction = dh / norm if self.eq2 else np.sign(dh)
                _, q = self._feasible(target, theta - self.k * h * direction, theta)
        self.q = q
        return q


class GPMFloor:
    """``q̇ = J⁺ẋ + k N ∇H_v``, ``J⁺ = Jᵀ(JJᵀ)⁻¹``, forward Euler, open loop; ``psi``: Eq. 1's adaptive k;
    ``tolerance``: then ``q ← q + J⁺e`` until ``‖e‖ ≤ tolerance`` (improved GPM)."""

    family = "gpm"

    def __init__(self, k: float | None = None, psi: float | None = None, tolerance: float | None = None,
                 max_iterations: int = 50):
        self.k, self.psi, self.tolerance, self.max_iterations = k, psi, tolerance, max_iterations

    def reset(self, inputs) -> None:
        self.arm = LeanArm(inputs)
        self.q = np.array(inputs.q0, float)
        self.previous = inputs.start
        self.eye = np.eye(len(self.q))

    def step(self, target, dt: float) -> np.ndarray:
        arm, q = self.arm, self.q
        J = arm.jacobian(q)
        J_pinv = np.linalg.solve(J @ J.T, J).T
        task = J_pinv @ (arm.difference(self.previous, target) / dt)
        _, grad = arm.criterion(q)
        projected = (self.eye - J_pinv @ J) @ grad
        if self.psi is None:
            gain = self.k
        else:
            norm = float(np.linalg.norm(projected))
            gain = 0.0 if norm <= 1e-12 else self.psi * float(np.linalg.norm(task)) / norm
        q = arm.clip(q + (task + gain * projected) * dt)
        if self.tolerance is not None:
            for _ in range(self.max_iterations):
                error = arm.error(target, q)
                if np.linalg.norm(error) <= self.tolerance:
                    break
                J = arm.jacobian(q)
                q = arm.clip(q + np.linalg.solve(J @ J.T, J).T @ error)
        self.q, self.previous = q, target
        return q


class QPFloor:
    """One QP per sub-step: ``min ½‖Jv − (ẋ + Ke)‖² + ½ε‖v‖²`` with the joint limits and a damper row
    ``(∂d/∂q) v ≥ −ξ (d − d_s)/(d_i − d_s)`` only for the pairs inside d_i, by qpsolvers."""

    family = "qp"

    def __init__(self, solver: str, feedback: float, regularization: float, d_influence: float, d_safety: float,
                 xi: float, substep: float):
        self.solver, self.feedback, self.eps = solver, feedback, regularization
        self.d_i, self.d_s, self.xi, self.substep = d_influence, d_safety, xi, substep

    def reset(self, inputs) -> None:
        self.arm = LeanArm(inputs)
        self.q = np.array(inputs.q0, float)
        self.previous = inputs.start
        self.v_max = inputs.v_max
        self.warm = np.zeros(len(self.q))
        self.eye = np.eye(len(self.q))

    def step(self, target, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / self.substep - 1e-9))
        start = self.previous
        for j in range(1, n + 1):
            end = target if j == n else self.arm.between(start, target, j / n)
            self._sub_step(self.previous, end, dt / n)
            self.previous = end
        return self.q

    def _sub_step(self, previous, target, dt: float) -> None:
        arm, q = self.arm, self.q
        J = arm.jacobian(q)
        xdot = arm.difference(previous, target) / dt + self.feedback * arm.error(previous, q)
        d = arm.distances(q)
        active = np.flatnonzero(d < self.d_i)
        G = h = None
        if len(active):
            pin.computeJointJacobians(arm.model, arm.data, q)
            G = -np.array([arm.pair_gradient(int(k)) for k in active])
            h = min(self.xi, (self.d_i - self.d_s) / dt) * (d[active] - self.d_s) / (self.d_i - self.d_s)
        lb = np.maximum(-self.v_max, (arm.q_lower - q) / dt)
        ub = np.minimum(self.v_max, (arm.q_upper - q) / dt)
        P, c = J.T @ J + self.eps * self.eye, -J.T @ xdot
        if self.solver == "daqp":  # as the method: daqp itself, its bounds first, then G's rows
            import daqp

            rows = 0 if G is None else len(G)
            upper = np.concatenate([ub, h]) if rows else ub
            lower = np.concatenate([lb, np.full(rows, -1e30)]) if rows else lb
            v, _, flag, _ = daqp.solve(P, c, G if rows else np.zeros((0, len(c))), upper, lower,
                                       np.zeros(len(upper), dtype=ctypes.c_int), primal_start=self.warm)
            v = v if flag > 0 else None
        else:
            v = qpsolvers.solve_qp(P, c, G, h, lb=lb, ub=ub, solver=self.solver, initvals=self.warm)
        if v is None:
            raise RuntimeError("QP found no solution")
        self.warm = v
        self.q = arm.clip(q + v * dt)
