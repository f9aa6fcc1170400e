"""The stepwise self-motion method (paper §2, Fig. 1).

At each sample:

1. lock θs and move the other joints so the end point hits the sample exactly:
   ``q = G(target, θs)`` (the analytic manifold on the branch of q0, or the numeric one);
2. move θs along the self-motion manifold to lower H_v:
   Eq. 2 (r = 1): ``θs ← θs − k H_v ∇H_v / |∇H_v|``; Eq. 3 (r > 1):
   ``θs ← θs − k H_v sgn(dH_v/dθs)`` per component; no change where the gradient is 0;
   then ``q = G(target, θs)``.

``dH_v/dθs = Tᵀ ∇H_v`` with T = dG/dθs the manifold's tangent (J's null space):
``J_o dq_o + J_s dθs = 0`` gives ``dq_o/dθs = −J_o⁻¹ J_s``; no finite differences.
A step that would leave the feasible set is shortened (clipped to the analytic interval,
then halved), never turned into NaN; the branch is that of q0 throughout.
"""

from __future__ import annotations

import math

import numpy as np

from redbench import (
    Method,
    MethodFailure,
    Param,
    Requirements,
    criterion_gradient,
    self_motion_bounds,
    self_motion_coordinate,
    self_motion_dimension,
)
from redbench.methods.manifold_numeric import NumericManifold

INTERVAL_MARGIN = 1e-12
MAX_HALVINGS = 30
GRADIENT_EPS = 1e-12  # relative: a self-motion derivative below this is rounding noise
BISECTION_TOL = 1e-10  # rad or m: how close to the feasible set's boundary a clipped θs ends
SEARCH_START, SEARCH_DOUBLINGS = 1e-6, 40  # rad or m: the probes of nearest_feasible around θs
ON_MANIFOLD_TOL = 1e-8  # rad or m: q0 must be reproduced by its branch of the analytic manifold


def _rounding_to_zero(derivative: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``dH_v/dθs`` with components at rounding level set to 0: ``|d_i| ≤ GRADIENT_EPS · max_j s_j``,
    ``s_j = Σ_i |T_ij| |∂H/∂q_i|`` the size of the terms summed into component j. At a stationary
    point of H_v along the manifold (or a self-motion joint H does not depend on, such as the Panda's
    hand rotation), Eq. 2's normalisation and Eq. 3's per-component sign would otherwise turn the
    sign of rounding noise into a full step of k·H_v (the paper: "no change where the gradient is
    0")."""
    return np.where(np.abs(derivative) <= GRADIENT_EPS * float(np.max(scale)), 0.0, derivative)


def nearest_feasible(feasible, theta: float, fallback: float, low: float, high: float,
                     tol: float = BISECTION_TOL) -> float | None:
    """The feasible θs (1-D, within ``[low, high]``) nearest to an infeasible ``theta``: if ``fallback``
    differs and is feasible, the end of its feasible piece towards theta by bisection between the two;
    else probes at ``theta ± 1e-6 · 2^i`` until one is feasible, then bisection back towards theta.
    The result is feasible and within ``tol`` of the feasible set's boundary; None if nothing is."""
    def bisect(inside: float, outside: float) -> float:
        while abs(outside - inside) > tol:
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if feasible(mid) else (inside, mid)
        return inside

    if fallback != theta and feasible(fallback):
        return bisect(fallback, theta)
    previous = {-1.0: theta, 1.0: theta}
    for i in range(SEARCH_DOUBLINGS):
        h = SEARCH_START * 2.0**i
        for side in (-1.0, 1.0):
            x = min(max(theta + side * h, low), high)
            if x != previous[side] and feasible(x):
                return bisect(x, previous[side])
            previous[side] = x
        if previous[-1.0] == low and previous[1.0] == high:
            break
    return None


class StepwiseSelfMotion(Method):
    name = "stepwise"
    summary = "stepwise self-motion manifold (paper §2): exact tracking, then θs descends H_v"
    params = (
        Param("k", float, 0.003, "rad (or m) per unit of H", "scale factor of Eq. 2/3", low=0.0),
        Param("rule", str, "auto", "", "update rule: eq2, eq3, or auto (eq2 if r = 1 else eq3)",
              choices=("auto", "eq2", "eq3")),
        Param("manifold", str, "auto", "", "analytic, numeric, or auto (analytic where the robot has one)",
              choices=("auto", "analytic", "numeric")),
    )
    requires = Requirements(self_motion=True)

    def reset(self, problem, q0: np.ndarray) -> None:
        self.problem = problem
        self.robot = problem.robot
        self.evaluator = problem.distances()
        self.data = self.robot.model.createData()
        self.s = list(self.robot.self_motion_indices(problem.task_space))
        self.o = [i for i in range(self.robot.nq) if i not in self.s]
        analytic = self.robot.manifold(problem.task_space)
        if self.p["manifold"] == "analytic" and analytic is None:
            raise MethodFailure(f"robot {self.robot.name!r} has no analytic manifold")
        self.analytic = analytic if self.p["manifold"] != "numeric" else None
        self.numeric = None if self.analytic else NumericManifold(problem)
        self.branch = self.analytic.branch_of(q0) if self.analytic else None
        # θs: the analytic manifold's coordinate (a joint's value, or the iiwa's arm angle), else the numeric
        # manifold's joints self.s
        manifold = self.analytic if self.analytic is not None else self.numeric
        self.r = self_motion_dimension(manifold)
        if self.r == 1:
            self.bounds = self_motion_bounds(manifold, self.robot.q_lower, self.robot.q_upper)
        self.theta = self_motion_coordinate(manifold, q0)
        if self.analytic is not None:
            start = self.analytic.configuration(problem.target(problem.path.start), self.theta,
                                                self.branch, near=np.asarray(q0)).q
            if start is None or np.max(np.abs(start - q0)) > ON_MANIFOLD_TOL:
                raise MethodFailure(f"q0 is not on robot {self.robot.name!r}'s analytic manifold (no branch reproduces "
                                    "it); use manifold = \"numeric\"")
        self.search_interval = bool(getattr(self.analytic, "interval_by_search", False))
        self.segment_feasible = getattr(self.analytic, "segment_feasible", None)
        self.closed_interval = self.analytic is not None and self.r == 1 and not self.search_interval
        self.closed_form_tangent = getattr(self.analytic, "tangent", None) if self.r == 1 else None
        rule = self.p["rule"]
        self.rule = ("eq2" if self.r == 1 else "eq3") if rule == "auto" else rule
        self.k = self.p["k"]
        self.q = np.array(q0, dtype=float)

    # --- the manifold ------------------------------------------------------------------
    def _on_manifold(self, target, theta_s: np.ndarray):
        if self.analytic is not None:
            return self.analytic.configuration(target, theta_s, self.branch, near=self.q).q
        return self.numeric.configuration(target, theta_s, self.q).q

    def _feasible_theta(self, target, theta_s: np.ndarray, fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """θs moved as little as needed to be feasible. The locked θs (``theta_s`` is ``fallback``) is kept
        wherever ``G(target, θs)`` exists, and no feasible interval is computed for it. A moved θs on a manifold
        with a closed-form interval (the 3R, the window) is clipped into the piece of the feasible set that holds
        ``fallback`` (the last feasible θs), then its step from ``fallback`` is halved: a step must not jump a gap
        of the feasible set into another piece, where ``G`` exists too. For r = 1 on a manifold whose feasible set
        has no closed form (``interval_by_search``: the Panda, the UR5 on its rail; and every numeric manifold) an
        infeasible θs goes to the end of the feasible piece found by :func:`nearest_feasible` (the interval's end,
        to 1e-10), the same rule as clipping. Where the moved θs is feasible and no gap lies between it and
        ``fallback`` (the manifold's ``segment_feasible``, a closed-form test), it is kept without the interval."""
        locked = theta_s is fallback  # the step's first call: θs as it was
        theta = np.array(theta_s, dtype=float)
        q = self._on_manifold(target, theta)
        if q is not None and (not self.closed_interval or locked
                              or (self.segment_feasible is not None
                                  and self.segment_feasible(target, float(fallback[0]), float(theta[0])))):
            return theta, q
        if self.r == 1 and (self.search_interval or self.analytic is None):
            low, high = self.bounds
            found = nearest_feasible(lambda x: self._on_manifold(target, np.array([x])) is not None,
                                     float(theta[0]), float(fallback[0]), low, high)
            if found is None:
                raise MethodFailure("target out of reach: no feasible configuration on the self-motion manifold")
            theta = np.array([found])
            return theta, self._on_manifold(target, theta)
        if self.analytic is not None and self.r == 1:
            interval = self.analytic.feasible_interval(target, near=float(fallback[0]), branch=self.branch)
            if interval is None:
                raise MethodFailure("target out of reach: the self-motion manifold is empty")
            theta[0] = min(max(theta[0], interval.low + INTERVAL_MARGIN), interval.high - INTERVAL_MARGIN)
        for _ in range(MAX_HALVINGS):
            q = self._on_manifold(target, theta)
            if q is not None:
                return theta, q
            theta = fallback + 0.5 * (theta - fallback)
        q = self._on_manifold(target, fallback)
        if q is None:
            raise MethodFailure("no feasible configuration on the self-motion manifold for this sample")
        return np.array(fallback, dtype=float), q

    def self_motion_derivative(self, q: np.ndarray, grad_h: np.ndarray) -> np.ndarray:
        """``dH_v/dθs = Tᵀ ∇H_v``, T = dG/dθs: the manifold's closed-form tangent where it has one
        (the 3R and window manifolds, as the paper credits for its speed), else from
        ``J_o dq_o/dθs = −J_s`` with the Jacobian."""
        if self.closed_form_tangent is not None:
            return np.array([self._closed_form_derivative(q, grad_h)])
        J = self.robot.task_jacobian(q, self.problem.task_space, self.data)
        J_o, J_s = J[:, self.o], J[:, self.s]
        try:
            dq_o = -np.linalg.solve(J_o, J_s)
        except np.linalg.LinAlgError:
            return np.zeros(len(self.s))  # singular sub-problem: no tangent, no update
        if not np.all(np.isfinite(dq_o)) or np.linalg.cond(J_o) > 1e10:
            return np.zeros(len(self.s))
        scale = np.abs(grad_h[self.s]) + np.abs(dq_o).T @ np.abs(grad_h[self.o])
        return _rounding_to_zero(grad_h[self.s] + dq_o.T @ grad_h[self.o], scale)

    def _closed_form_derivative(self, q: np.ndarray, grad_h: np.ndarray) -> float:
        """``Tᵀ∇H_v`` with the closed-form tangent, 0 where there is none or at rounding level (the
        filter of :func:`_rounding_to_zero`, on floats)."""
        tangent = self.closed_form_tangent(q)
        if tangent is None:
            return 0.0
        dh = float(tangent @ grad_h)
        return 0.0 if abs(dh) <= GRADIENT_EPS * float(np.abs(tangent) @ np.abs(grad_h)) else dh

    # --- one sample -----------------------------------------------------------------------
    def step(self, target, t: float, dt: float) -> np.ndarray:
        theta_s = self.theta
        # 1) θs locked: track the sample exactly with the other joints
        theta_s, q = self._feasible_theta(target, theta_s, theta_s)
        self.q, self.theta = q, theta_s
        # 2) self-motion: move θs along the manifold to lower H_v
        h, grad_h = criterion_gradient(self.problem, self.evaluator, q)
        if h > 0.0:
            if self.closed_form_tangent is not None:  # r = 1: Eq. 2's dH/|dH| is Eq. 3's sign
                dh = self._closed_form_derivative(q, grad_h)
                if dh != 0.0:
                    self.theta, q = self._feasible_theta(target, theta_s - self.k * h * math.copysign(1.0, dh),
                                                         theta_s)
            else:
                dh = self.self_motion_derivative(q, grad_h)
                norm = np.linalg.norm(dh)
                if norm > 0.0:
                    direction = dh / norm if self.rule == "eq2" else np.sign(dh)
                    self.theta, q = self._feasible_theta(target, theta_s - self.k * h * direction, theta_s)
        self.q = q
        return q.copy()
