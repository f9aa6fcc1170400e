"""QP-based differential IK with joint limits and a velocity damper per obstacle pair.

At each sample, with ``v = q̇`` (rad/s, m/s):

``min_v ½‖J v − (ẋ + K e)‖² + ½ ε ‖v‖²``
subject to
``max(−v_max, (q_lo − q)/dt) ≤ v ≤ min(v_max, (q_hi − q)/dt)`` and, for every robot–obstacle
pair with clearance ``d < d_i``, the damper ``(∂d/∂q) v ≥ −ξ (d − d_s)/(d_i − d_s)``, with
ξ capped at ``(d_i − d_s)/dt`` so that the linearised step ``d + ḋ dt`` stays ≥ d_s;
then ``q ← q + v dt``. ``ẋ`` comes from consecutive samples, ``e = x_k − x(q_k)``.

A sample longer than the internal period ``substep`` (10 ms by default) is split into
``n = ⌈dt/substep⌉`` equal sub-steps towards interpolated targets, each one QP: the damper is a
linearisation, and its second-order error grows with the step (at S1's 100 ms samples one step
per sample let the clearance fall to −0.05 mm; at 10 ms it stays above d_s).

As a QP: ``P = JᵀJ + εI``, ``c = −Jᵀ(ẋ + K e)``, ``G = −∂d/∂q``, ``h = ξ (d − d_s)/(d_i − d_s)``.
Every pair keeps its row (inactive rows get ``h = 1e20``) so the problem's structure stays
the same from step to step, and the previous solution warm-starts the solver.
"""

from __future__ import annotations

import math

import numpy as np
import qpsolvers
import scipy.sparse

from redbench import (
    PERIOD_PARAM,
    MethodFailure,
    Param,
    ParameterError,
    Requirements,
    VelocityMethod,
    interpolate_target,
    task_difference,
    task_error,
)

INACTIVE = 1e20
TIGHT = {"osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "raise_error": False,
                  "max_iter": 100000, "verbose": False}}
# daqp: exact active-set, the fastest on these small dense problems; OSQP (ADMM) is kept as an option,
# but at the accuracy the damper needs it stops at its iteration cap on some solvable problems.
DEFAULT_SOLVER = "daqp" if "daqp" in qpsolvers.available_solvers else "osqp"


class QPIK(VelocityMethod):
    name = "qp"
    summary = "QP differential IK (qpsolvers): limits and velocity dampers from coal distances"
    requires = Requirements(dependencies=("qpsolvers",))
    params = (
        Param("solver", str, DEFAULT_SOLVER, "", "any qpsolvers solver installed here (default daqp where installed)"),
        Param("feedback", float, 5.0, "1/s", "gain K on the task error (keep K·dt ≤ 1)", low=0.0),
        Param("regularization", float, 1e-6, "", "ε, the damping of ‖q̇‖²", low=0.0),
        Param("d_influence", float, 0.02, "m", "d_i: the damper acts below this clearance", low=0.0),
        Param("d_safety", float, 0.0002, "m", "d_s: clearance the damper keeps", low=0.0),
        Param("xi", float, 0.5, "m/s", "ξ: damper speed gain", low=0.0),
        Param("substep", float, 0.01, "s", "internal period: a longer sample is split into sub-steps", low=1e-5),
        PERIOD_PARAM,
    )

    def __init__(self, **params):
        super().__init__(**params)
        if self.p["solver"] not in qpsolvers.available_solvers:
            raise ParameterError(f"method 'qp': parameter 'solver' = {self.p['solver']!r} is not installed; "
                                 f"available: {', '.join(sorted(qpsolvers.available_solvers))}")
        if self.p["d_safety"] >= self.p["d_influence"]:
            raise ParameterError("method 'qp': parameter 'd_safety' must be below 'd_influence'")

    def reset(self, problem, q0: np.ndarray) -> None:
        super().reset(problem, q0)
        n = self.robot.nq
        self.eye = np.eye(n)
        self.v_max = self.robot.v_max
        self.warm = np.zeros(n)
        self.settings = TIGHT.get(self.p["solver"], {})

    def step(self, target, t: float, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / self.p["substep"] - 1e-9))
        start = self.previous_target
        for j in range(1, n + 1):
            end = target if j == n else interpolate_target(self.problem, start, target, j / n)
            self.sub_step(self.previous_target, end, t - dt + j * dt / n, dt / n)
            self.previous_target = end
        return self.q.copy()

    def sub_step(self, previous, target, t: float, dt: float) -> None:
        """One QP from ``previous`` to ``target`` over ``dt`` (s): updates ``self.q``."""
        p, q = self.p, self.q
        J = self.robot.task_jacobian(q, self.problem.task_space, self.data)
        xdot = task_difference(self.problem, previous, target) / dt
        xdot = xdot + p["feedback"] * task_error(self.problem, q, previous, self.data)
        P = J.T @ J + p["regularization"] * self.eye
        c = -J.T @ xdot
        d = self.evaluator.raw_distances(q)
        span = p["d_influence"] - p["d_safety"]
        xi = min(p["xi"], span / dt)  # so the linearised step never crosses d_s
        near = d < p["d_influence"]
        h = np.where(near, xi * (d - p["d_safety"]) / span, INACTIVE)
        G = np.zeros((len(d), self.robot.nq))  # rows of pairs beyond d_i stay inactive: no gradient needed
        for k in np.flatnonzero(near):
            G[k] = -self.evaluator.pair_gradient(q, int(k))
        lb = np.maximum(-self.v_max, (self.robot.q_lower - q) / dt)
        ub = np.minimum(self.v_max, (self.robot.q_upper - q) / dt)
        if self.p["solver"] == "osqp":  # OSQP takes sparse matrices
            P, G = scipy.sparse.csc_matrix(P), scipy.sparse.csc_matrix(G)
        problem = qpsolvers.Problem(P, c, G, h, lb=lb, ub=ub)
        solution = qpsolvers.solve_problem(problem, solver=p["solver"], initvals=self.warm, **self.settings)
        info = solution.extras.get("info")
        if info is not None and "interrupted" in str(getattr(info, "status", "")):
            raise KeyboardInterrupt  # the solver caught Ctrl-C: pass it on, it is not a failure
        v = solution.x if solution.found else None
        if v is None or not np.all(np.isfinite(v)):
            raise MethodFailure(f"QP ({p['solver']}) found no solution at t = {t:.4g} s")
        self.warm = v
        self.q = np.minimum(np.maximum(q + v * dt, self.robot.q_lower), self.robot.q_upper)
