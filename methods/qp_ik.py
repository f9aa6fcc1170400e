"""QP-based differential IK with joint limits and a velocity damper per obstacle pair.

At each sample, with ``v = q̇`` (rad/s, m/s):

``min_v ½‖J v − (ẋ + K e)‖² + ½ ε ‖v‖²``
subject to
``max(−v_max, (q_lo − q)/dt) ≤ v ≤ min(v_max, (q_hi − q)/dt)`` and, for every robot–obstacle
pair with clearance ``d < d_i``, the damper ``(∂d/∂q) v ≥ −ξ (d − d_s)/(d_i − d_s)``, with
ξ capped at ``(d_i − d_s)/dt`` so that the linearised step ``d + ḋ dt`` stays ≥ d_s;
then ``q ← q + v dt``. ``ẋ`` comes from consecutive samples, ``e = x_k − x(q_k)``.

A sample longer than the internal period ``substep`` (10 ms by default) needs more than one linearisation:
the damper's second-order error grows with the step (at S1's 100 ms samples one QP per sample let the
clearance fall to −0.05 mm) and so does the task's (the tracking error is proportional to the step). Two
rules (``substep_rule``):

* ``"corrected"`` (the default), error- and distance-driven: the sample is one QP as above over the whole
  ``dt``, then corrections at the sample while the task error exceeds ``CORRECTED_TASK_TOL`` (1e-9 m or rad)
  or a pair within d_i is below what the sample's damper allows, at most ``CORRECTIONS`` (3): each the
  position-level QP ``min_Δq ½‖J Δq − e‖² + ½ε‖Δq‖²`` at the configuration reached (e the task error at the
  sample), with the sample's joint bounds on the whole displacement (``|q + Δq − q_start| ≤ v_max dt``, within
  the position limits) and, per pair within d_i, ``d + (∂d/∂q) Δq ≥ a`` where ``a = d₀ − min(ξ dt, d_i − d_s)
  (d₀ − d_s)/(d_i − d_s)``, d₀ the pair's clearance at the sample's start (capped at d_i): the velocity
  damper's bound over the sample, relinearised where the step went. Where that bound is still missed (by more
  than ``ALLOWED_SLACK``, 1 µm) after the corrections, or a QP has no solution, the sample is taken again from
  its start with the fixed sub-steps (``fallbacks`` counts them);
* ``"fixed"``: ``n = ⌈dt/substep⌉`` equal sub-steps towards interpolated targets, each one QP (the rule
  before; at 10 ms the clearance stays above d_s).

A sample no longer than ``substep`` is one QP under both.

As a QP: ``P = JᵀJ + εI``, ``c = −Jᵀ(ẋ + K e)``, ``G = −∂d/∂q``, ``h = ξ (d − d_s)/(d_i − d_s)``,
one row per pair within d_i (a pair beyond it has no constraint). With OSQP, set up once per run,
every pair keeps its row (inactive rows get ``h = 1e20``) so the problem's structure stays the same
from step to step. The previous solution warm-starts the solver.
"""

from __future__ import annotations

import math
import warnings
from ctypes import c_int

import numpy as np
import qpsolvers
import scipy.sparse
from qpsolvers.warnings import SparseConversionWarning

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
from redbench.methods.failures import LibraryFailures

INACTIVE = 1e20
TIGHT = {"osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "raise_error": False,
                  "max_iter": 100000, "verbose": False}}
# daqp: exact active-set, the fastest on these small dense problems; OSQP (ADMM) is kept as an option,
# but at the accuracy the damper needs it stops at its iteration cap on some solvable problems.
# qpsolvers warns on every solve that a dense problem is converted for a sparse solver (OSQP); the conversion
# is what the solver needs, and the warnings filled a run's progress output (one per QP)
warnings.filterwarnings("ignore", category=SparseConversionWarning)
DEFAULT_SOLVER = "daqp" if "daqp" in qpsolvers.available_solvers else "osqp"
CORRECTIONS = 3  # the corrected rule's largest number of corrections per sample
CORRECTED_TASK_TOL = 1e-9  # m or rad: the task error at which the corrections stop
ALLOWED_SLACK = 1e-6  # m: how far below the sample's damper bound a corrected configuration may end (linearisation)
NO_LOWER = -1e30  # daqp's "no lower bound" (qpsolvers' own value)


def daqp_solve(P, c, G, h, lb, ub, warm) -> np.ndarray | None:
    """``min ½vᵀPv + cᵀv`` s.t. ``Gv ≤ h``, ``lb ≤ v ≤ ub`` by ``daqp.solve`` itself, with the arguments
    qpsolvers' ``daqp_solve_problem`` builds (the bounds first, then G's rows; warm start ``primal_start``):
    the same solution, without the ``Problem`` object, its checks and the ``Solution`` (two thirds of a solve's
    cost on these 3–7 variable problems); None where daqp reports no solution."""
    import daqp

    rows = 0 if G is None else len(G)
    upper = np.concatenate([ub, h]) if rows else ub
    lower = np.concatenate([lb, np.full(rows, NO_LOWER)]) if rows else lb
    A = G if rows else np.zeros((0, len(c)))
    x, _, exitflag, _ = daqp.solve(P, c, A, upper, lower, np.zeros(len(upper), dtype=c_int), primal_start=warm)
    return x if exitflag > 0 else None


class PersistentOSQP:
    """One OSQP solver for a whole run, set up once and updated every step (new values, same sparsity
    pattern: P's upper triangle and A = [G; I] kept dense), warm-started from the previous step.
    A new OSQP per step would redo the setup (and its factorisation's symbolic part) every time."""

    def __init__(self, n: int, m: int, settings: dict):
        import osqp

        self.osqp, self.n, self.m = osqp, n, m
        # polishing: an active-set refinement of the ADMM solution (as exact as daqp where it succeeds)
        self.settings = {**{k: v for k, v in settings.items() if k != "raise_error"}, "polishing": True}
        self.rows, self.cols = np.triu_indices(n)
        order = np.lexsort((self.rows, self.cols))  # CSC: column by column, rows ascending
        self.rows, self.cols = self.rows[order], self.cols[order]
        self.P_indptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
        self.A_indices = np.tile(np.arange(m + n), n)
        self.A_indptr = np.arange(0, (m + n) * (n + 1), m + n)
        self.solver = None

    def solve(self, P, c, G, h, lb, ub, warm) -> np.ndarray | None:
        """The solution, or None; a reused solver that does not converge is set up afresh once
        (as a new solver per step would be), so reuse never loses a solution."""
        x = self._solve(P, c, G, h, lb, ub, warm)
        if x is None:
            self.solver = None
            x = self._solve(P, c, G, h, lb, ub, warm)
        return x

    def _solve(self, P, c, G, h, lb, ub, warm) -> np.ndarray | None:
        Px = P[self.rows, self.cols]
        A = np.vstack([G, np.eye(self.n)])
        Ax = A.ravel(order="F")
        lower = np.concatenate([np.full(self.m, -np.inf), lb])
        upper = np.concatenate([h, ub])
        if self.solver is None:
            shape = (self.n, self.n)
            P_csc = scipy.sparse.csc_matrix((Px, self.rows, self.P_indptr), shape=shape)
            A_csc = scipy.sparse.csc_matrix((Ax, self.A_indices, self.A_indptr), shape=(self.m + self.n, self.n))
            self.solver = self.osqp.OSQP()
            self.solver.setup(P=P_csc, q=c, A=A_csc, l=lower, u=upper, **self.settings)
        else:
            self.solver.update(q=c, l=lower, u=upper, Px=Px, Ax=Ax)
        self.solver.warm_start(x=warm)
        result = self.solver.solve(raise_error=False)
        if "interrupted" in str(result.info.status):
            raise KeyboardInterrupt  # the solver caught Ctrl-C: pass it on, it is not a failure
        return result.x if result.info.status_val == self.osqp.SolverStatus.OSQP_SOLVED else None


class QPIK(VelocityMethod):
    name = "qp"
    summary = "QP differential IK (qpsolvers): limits and velocity dampers from coal distances"
    requires = Requirements(dependencies=("qpsolvers",))
    like_for_like = ({"substep_rule": "fixed"},
                     "the default corrected rule adds, per sample, up to 3 Newton-type QPs at the sample that no peer "
                     "is given: its row answers 'how well does the QP IK as shipped track'; the fixed rule sub-steps "
                     "at 10 ms towards interpolated targets as pink, mink and Drake's DiffIK do: its row answers 'how "
                     "does the QP formulation compare with the peers' like for like'")
    params = (
        Param("solver", str, DEFAULT_SOLVER, "", "any qpsolvers solver installed here (default daqp where installed)"),
        Param("feedback", float, 5.0, "1/s", "gain K on the task error (keep K·dt ≤ 1)", low=0.0),
        Param("regularization", float, 1e-6, "", "ε, the damping of ‖q̇‖²", low=0.0),
        Param("d_influence", float, 0.02, "m", "d_i: the damper acts below this clearance", low=0.0),
        Param("d_safety", float, 0.0002, "m", "d_s: clearance the damper keeps", low=0.0),
        Param("xi", float, 0.5, "m/s", "ξ: damper speed gain", low=0.0),
        Param("substep", float, 0.01, "s", "internal period: a longer sample is split (fixed) or corrected", low=1e-5),
        Param("substep_rule", str, "corrected", "", "corrected: a sample longer than substep is one QP and up to 3 "
              "corrections (module docstring); fixed: it is split into ⌈dt/substep⌉ sub-steps",
              choices=("corrected", "fixed")),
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
        self.damping = self.p["regularization"] * self.eye  # εI
        self.gains = (self.p["feedback"], self.p["d_influence"], self.p["d_safety"])
        self.xi, self.task_space = self.p["xi"], problem.task_space
        self.warm = np.zeros(n)
        self.fallbacks = 0  # samples the corrected rule took again with the fixed sub-steps
        self.failures = LibraryFailures()  # the solver's "no solution" where the corrected rule went on
        self.settings = TIGHT.get(self.p["solver"], {})
        self.osqp = None
        if self.p["solver"] == "osqp":
            self.osqp = PersistentOSQP(n, len(problem.distance_model.pair_offsets), self.settings)

    def _sub_step_count(self, dt: float) -> int:
        """n = ⌈dt/substep⌉ (at least 1): the fixed rule's sub-steps for a sample of dt (s)."""
        return max(1, math.ceil(dt / self.p["substep"] - 1e-9))

    def step(self, target, t: float, dt: float) -> np.ndarray:
        n = self._sub_step_count(dt)
        if n > 1 and self.p["substep_rule"] == "corrected":
            return self.corrected_step(target, t, dt)
        return self._sub_steps(target, t, dt, n)

    def _sub_steps(self, target, t: float, dt: float, n: int) -> np.ndarray:
        """The fixed rule: n equal sub-steps towards targets interpolated from the last one."""
        start = self.previous_target
        for j in range(1, n + 1):
            end = target if j == n else interpolate_target(self.problem, start, target, j / n)
            self.sub_step(self.previous_target, end, t - dt + j * dt / n, dt / n)
            self.previous_target = end
        return self.q.copy()

    def corrected_step(self, target, t: float, dt: float) -> np.ndarray:
        """One QP over the whole sample, then up to ``CORRECTIONS`` corrections at the sample (the module
        docstring): updates ``self.q``."""
        _, d_influence, d_safety = self.gains
        span = d_influence - d_safety
        q_start, warm_start, previous = self.q.copy(), self.warm.copy(), self.previous_target
        entry = np.minimum(self.evaluator.raw_distances(q_start), d_influence)
        allowed = entry - min(self.xi * dt, span) * (entry - d_safety) / span  # the sample's damper, per pair
        try:
            self.sub_step(previous, target, t, dt)
        except MethodFailure as exc:
            self.failures.record(t, str(exc))
            return self._fixed_from(q_start, warm_start, previous, target, t, dt)
        self.previous_target = target

        def bound_met(d: np.ndarray, near: np.ndarray) -> bool:
            return bool(np.all(d[near] >= allowed[near] - ALLOWED_SLACK))

        for _ in range(CORRECTIONS):
            q = self.q
            error = task_error(self.problem, q, target, self.data)
            d = self.evaluator.raw_distances(q)
            near = np.flatnonzero(d < d_influence)
            if bound_met(d, near) and np.max(np.abs(error)) <= CORRECTED_TASK_TOL:
                return self.q.copy()
            J = self.robot.task_jacobian(q, self.task_space, self.data)
            moved = q - q_start
            lb = np.maximum(-self.v_max * dt - moved, self.q_lower - q)
            ub = np.minimum(self.v_max * dt - moved, self.q_upper - q)
            G = h = None
            if len(near):
                G = -np.array([self.evaluator.pair_gradient(q, int(k)) for k in near])
                h = (d[near] - allowed[near]) / dt
            # solved for the rate Δq/dt (rad/s), the velocity step's scale: the solvers' tolerances then mean the same
            rate = self._solve(J.T @ J + self.damping, -J.T @ error / dt, G, h, lb / dt, ub / dt, np.zeros(len(q)))
            if rate is None:
                self.failures.record(t, f"correction QP ({self.p['solver']}) found no solution at t = {t:.4g} s")
                break  # no correction within the bounds: the configuration reached is judged as it is
            self.q = self.clip(q + rate * dt)
        d = self.evaluator.raw_distances(self.q)
        if bound_met(d, np.flatnonzero(d < d_influence)):
            return self.q.copy()
        return self._fixed_from(q_start, warm_start, previous, target, t, dt)  # the damper's bound not met

    def diagnostics(self) -> dict[str, float]:
        """``fallbacks`` (samples the corrected rule took again with the fixed sub-steps) and the solver's own
        failures where the rule went on (``library_failures``, the time of the first)."""
        return {"fallbacks": float(self.fallbacks), **self.failures.diagnostics()}

    def _fixed_from(self, q_start, warm_start, previous, target, t: float, dt: float) -> np.ndarray:
        """The sample again from its start with the fixed sub-steps (the corrected rule's fallback)."""
        self.q, self.warm, self.previous_target = q_start.copy(), warm_start.copy(), previous
        self.fallbacks += 1
        return self._sub_steps(target, t, dt, self._sub_step_count(dt))

    def _solve(self, P, c, G, h, lb, ub, warm) -> np.ndarray | None:
        """The QP ``min ½xᵀPx + cᵀx`` s.t. ``Gx ≤ h`` (rows of G may be None), ``lb ≤ x ≤ ub`` with the chosen
        solver (a dense problem; OSQP through qpsolvers here, its persistent form is the velocity step's)."""
        if self.p["solver"] == "daqp":
            return daqp_solve(P, c, G, h, lb, ub, warm)
        solution = qpsolvers.solve_problem(qpsolvers.Problem(P, c, G, h, lb=lb, ub=ub), solver=self.p["solver"],
                                           initvals=warm, **self.settings)
        return solution.x if solution.found and np.all(np.isfinite(solution.x)) else None

    def sub_step(self, previous, target, t: float, dt: float) -> None:
        """One QP from ``previous`` to ``target`` over ``dt`` (s): updates ``self.q``."""
        q, problem = self.q, self.problem
        feedback, d_influence, d_safety = self.gains
        J = self.robot.task_jacobian(q, self.task_space, self.data)
        xdot = task_difference(problem, previous, target) / dt + feedback * task_error(problem, q, previous, self.data)
        P = J.T @ J + self.damping
        c = -J.T @ xdot
        d = self.evaluator.raw_distances(q)
        span = d_influence - d_safety
        xi = min(self.xi, span / dt)  # so the linearised step never crosses d_s
        near = np.flatnonzero(d < d_influence)
        lb = np.maximum(-self.v_max, (self.q_lower - q) / dt)
        ub = np.minimum(self.v_max, (self.q_upper - q) / dt)
        p = self.p
        if self.osqp is not None:  # every pair keeps its row (the persistent solver's structure)
            h = np.full(len(d), INACTIVE)
            h[near] = xi * (d[near] - d_safety) / span
            G = np.zeros((len(d), self.robot.nq))  # rows of pairs beyond d_i stay inactive: no gradient needed
            for k in near:
                G[k] = -self.evaluator.pair_gradient(q, int(k))
            v = self.osqp.solve(P, c, G, h, lb, ub, self.warm)
        else:  # the rows of the pairs within d_i only: a row beyond it could never bind
            G = h = None
            if len(near):
                G = -np.array([self.evaluator.pair_gradient(q, int(k)) for k in near])
                h = xi * (d[near] - d_safety) / span
            v = self._solve(P, c, G, h, lb, ub, self.warm)
        if v is None or not np.all(np.isfinite(v)):
            raise MethodFailure(f"QP ({p['solver']}) found no solution at t = {t:.4g} s")
        self.warm = v
        self.q = self.clip(q + v * dt)
