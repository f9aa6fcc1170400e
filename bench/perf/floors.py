"""Lean floors: each built-in method family's step written as directly as the libraries allow.

A floor does the same work as its method (the same Pinocchio and coal calls, the same formulas
and the same feasibility handling) with nothing around it: no parameter objects, no helper
layers, no copies it does not need. ``redbench perf`` checks that a floor's trajectory equals its
method's to 1e-9 before timing it, so the ratio method / floor measures the framework, not the
algorithm. A floor steps like a method (``reset``, then ``step(target, t, dt)``), so both are
timed by the same loop.

What a floor includes: forward kinematics and the task Jacobian (``computeFrameJacobian``),
coal distances of every robot–obstacle pair (``computeDistances``), the closest criterion pair's
gradient (``computeJointJacobians`` and the witness-point Jacobian), the method's own algebra
(manifold, pseudo-inverse and projector, or the QP through qpsolvers with the same solver).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import qpsolvers

from redbench.method.toolkit import interpolate_target, task_difference, task_error

WORLD = pin.LOCAL_WORLD_ALIGNED


class _Lean:
    """Kinematics and distances straight from Pinocchio and coal for one problem."""

    def __init__(self, problem):
        robot, dm = problem.robot, problem.distance_model
        self.problem = problem
        self.model, self.data = robot.model, robot.model.createData()
        self.geometry, self.geometry_data = dm.geometry, pin.GeometryData(dm.geometry)
        self.frame = robot.task_frame_id
        self.rows = {"xy": 2, "xyz": 3, "pose": 6}[problem.task_space]
        self.q_lower, self.q_upper = robot.q_lower, robot.q_upper
        offsets = dm.pair_offsets if dm.dmin_mode == "centre" else np.zeros(len(dm.pair_offsets))
        self.criterion_offsets = np.where(dm.criterion_mask, offsets, np.inf)
        self.robot_joint = [dm.geometry.geometryObjects[p.first].parentJoint for p in dm.geometry.collisionPairs]
        self.k_p, self.lam = problem.criterion.k_p, problem.criterion.lam
        self.n_pairs = len(dm.pair_offsets)

    def distances(self, q: np.ndarray) -> np.ndarray:
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return np.fromiter((r.min_distance for r in self.geometry_data.distanceResults), float, self.n_pairs)

    def pair_gradient(self, q: np.ndarray, k: int) -> np.ndarray:
        """``∂d_k/∂q = −nᵀ J_p1`` (the obstacle is fixed); joint Jacobians must be current."""
        result = self.geometry_data.distanceResults[k]
        joint = self.robot_joint[k]
        J = pin.getJointJacobian(self.model, self.data, joint, WORLD)
        (rx, ry, rz) = np.asarray(result.getNearestPoint1()) - self.data.oMi[joint].translation
        normal = np.asarray(result.normal)
        nx, ny, nz = normal
        return -(normal @ J[:3] + np.array([ry * nz - rz * ny, rz * nx - rx * nz, rx * ny - ry * nx]) @ J[3:])

    def criterion(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """``(H_v, ∇H_v)``: Eq. 5 on the closest criterion pair."""
        d = self.distances(q) + self.criterion_offsets
        k = int(np.argmin(d))
        if d[k] > self.lam:
            return 0.0, np.zeros(self.model.nv)
        pin.computeJointJacobians(self.model, self.data, q)
        return self.k_p * (d[k] - self.lam) ** 2, 2.0 * self.k_p * (d[k] - self.lam) * self.pair_gradient(q, k)

    def error(self, target, q: np.ndarray) -> np.ndarray:
        """The task error at q (``task_error``: for a pose ``[p_d − p; log3(R_d Rᵀ)]``)."""
        return task_error(self.problem, q, target, self.data)

    def difference(self, a, b) -> np.ndarray:
        """``b − a`` of two targets (``task_difference``)."""
        return task_difference(self.problem, a, b)

    def between(self, a, b, alpha: float):
        """The target a fraction ``alpha`` of the way from a to b (``interpolate_target``)."""
        return interpolate_target(self.problem, a, b, alpha)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame, WORLD)[: self.rows]


class StepwiseFloor:
    """Paper §2 on a 1-D analytic manifold: track with θs locked, then ``θs ← θs − k H sgn(dH/dθs)``
    with the manifold's closed-form tangent; clip into the feasible interval, then halve."""

    family = "stepwise"

    def __init__(self, k: float):
        self.k = k

    def reset(self, problem, q0):
        self.lean = _Lean(problem)
        self.manifold = problem.robot.manifold(problem.task_space)
        self.s = problem.robot.self_motion_indices(problem.task_space)[0]
        self.branch = self.manifold.branch_of(q0)
        self.q = np.array(q0, float)

    def _feasible(self, target, theta: float, fallback: float):
        if getattr(self.manifold, "interval_by_search", False):  # the interval only where theta is infeasible
            point = self.manifold.configuration(target, np.array([theta]), self.branch, near=self.q)
            if point.feasible:
                return theta, point.q
        interval = self.manifold.feasible_interval(target, near=fallback, branch=self.branch)
        theta = min(max(theta, interval.low + 1e-12), interval.high - 1e-12)
        for _ in range(30):
            point = self.manifold.configuration(target, np.array([theta]), self.branch, near=self.q)
            if point.feasible:
                return theta, point.q
            theta = fallback + 0.5 * (theta - fallback)
        return fallback, self.manifold.configuration(target, np.array([fallback]), self.branch, near=self.q).q

    def step(self, target, t, dt):
        theta = float(self.q[self.s])
        theta, q = self._feasible(target, theta, theta)
        h, grad = self.lean.criterion(q)
        tangent = self.manifold.tangent(q) if h > 0.0 else None
        if tangent is not None:
            dh = float(tangent @ grad)
            if abs(dh) > 1e-12 * float(np.abs(tangent) @ np.abs(grad)):
                _, q = self._feasible(target, theta - self.k * h * math.copysign(1.0, dh), theta)
        self.q = q
        return q


class GPMFloor:
    """``q̇ = J⁺ẋ + k N ∇H_v``, forward Euler, open loop; ``psi`` for Eq. 1's adaptive k; with
    ``tolerance``, J⁺e corrections until the end point is within it (improved GPM)."""

    family = "gpm"

    def __init__(self, k: float | None = None, psi: float | None = None, tolerance: float | None = None,
                 max_iterations: int = 50):
        self.k, self.psi, self.tolerance, self.max_iterations = k, psi, tolerance, max_iterations

    def reset(self, problem, q0):
        self.lean = _Lean(problem)
        self.q = np.array(q0, float)
        self.previous = problem.target(problem.path.start)

    def step(self, target, t, dt):
        lean, q = self.lean, self.q
        J = lean.jacobian(q)
        J_pinv = np.linalg.solve(J @ J.T, J).T
        task = J_pinv @ (lean.difference(self.previous, target) / dt)
        _, grad = lean.criterion(q)
        projected = (np.eye(len(q)) - J_pinv @ J) @ grad
        if self.psi is None:
            gain = self.k
        else:
            norm = float(np.linalg.norm(projected))
            gain = 0.0 if norm <= 1e-12 else self.psi * float(np.linalg.norm(task)) / norm
        q = np.minimum(np.maximum(q + (task + gain * projected) * dt, lean.q_lower), lean.q_upper)
        if self.tolerance is not None:
            for _ in range(self.max_iterations):
                error = lean.error(target, q)
                if np.linalg.norm(error) <= self.tolerance:
                    break
                J = lean.jacobian(q)
                q = np.minimum(np.maximum(q + np.linalg.solve(J @ J.T, J).T @ error, lean.q_lower), lean.q_upper)
        self.q, self.previous = q, target
        return q


class QPFloor:
    """The QP IK's sub-step: ``min ½‖Jv − (ẋ + Ke)‖² + ½ε‖v‖²`` with limits and a damper row only for
    the pairs inside the influence distance, solved by the same qpsolvers solver."""

    family = "qp"

    def __init__(self, solver: str, feedback: float, regularization: float, d_influence: float, d_safety: float,
                 xi: float, substep: float):
        self.solver, self.feedback, self.eps = solver, feedback, regularization
        self.d_i, self.d_s, self.xi, self.substep = d_influence, d_safety, xi, substep

    def reset(self, problem, q0):
        self.lean = _Lean(problem)
        self.q = np.array(q0, float)
        self.previous = problem.target(problem.path.start)
        self.v_max = problem.robot.v_max
        self.warm = np.zeros(len(q0))

    def step(self, target, t, dt):
        n = max(1, math.ceil(dt / self.substep - 1e-9))
        start = self.previous
        for j in range(1, n + 1):
            end = target if j == n else self.lean.between(start, target, j / n)
            self._sub_step(self.previous, end, dt / n)
            self.previous = end
        return self.q

    def _sub_step(self, previous, target, dt):
        lean, q = self.lean, self.q
        J = lean.jacobian(q)
        xdot = lean.difference(previous, target) / dt + self.feedback * lean.error(previous, q)
        P = J.T @ J + self.eps * np.eye(len(q))
        d = lean.distances(q)
        active = np.flatnonzero(d < self.d_i)
        G = h = None
        if len(active):
            pin.computeJointJacobians(lean.model, lean.data, q)
            G = -np.array([lean.pair_gradient(q, int(k)) for k in active])
            h = min(self.xi, (self.d_i - self.d_s) / dt) * (d[active] - self.d_s) / (self.d_i - self.d_s)
        lb = np.maximum(-self.v_max, (lean.q_lower - q) / dt)
        ub = np.minimum(self.v_max, (lean.q_upper - q) / dt)
        v = qpsolvers.solve_qp(P, -J.T @ xdot, G, h, lb=lb, ub=ub, solver=self.solver, initvals=self.warm)
        self.warm = v
        self.q = np.minimum(np.maximum(q + v * dt, lean.q_lower), lean.q_upper)


def floor_for(method) -> object | None:
    """The floor of a configured built-in method (same parameters), or None where there is none
    (a plugin, a feedback gain, the numeric manifold)."""
    p = method.p
    if method.name == "stepwise":
        return StepwiseFloor(p["k"]) if p["manifold"] != "numeric" else None
    if method.name in ("gpm", "gpm-adaptive", "gpm-improved") and p.get("feedback", 0.0) == 0.0:
        if method.name == "gpm":
            return GPMFloor(k=p["k"])
        if method.name == "gpm-adaptive":
            return GPMFloor(psi=p["psi"])
        return GPMFloor(psi=p["psi"], tolerance=p["tolerance"], max_iterations=p["max_iterations"])
    if method.name == "qp":
        return QPFloor(p["solver"], p["feedback"], p["regularization"], p["d_influence"], p["d_safety"], p["xi"],
                       p["substep"])
    return None


def floor_can_run(floor, problem) -> bool:
    """Floors cover every task space; the stepwise floor needs a 1-D analytic manifold with a tangent."""
    if isinstance(floor, StepwiseFloor):
        manifold = problem.robot.manifold(problem.task_space)
        return manifold is not None and hasattr(manifold, "tangent") and len(manifold.self_motion) == 1
    return True
