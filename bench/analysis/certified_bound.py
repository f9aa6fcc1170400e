"""A certified achievable trajectory on any scene: a lower bound on the best achievable min clearance after q0 where
no 1-D self-motion manifold gives the dynamic programme (``best_achievable``) its states, such as the Panda's or the
xArm's xyz task (four free dimensions).

**The programme**, over the configurations ``q_1 … q_N`` at the scene's samples (q0 fixed) and a level t (m)::

    maximise t   subject to   task(q_k) = x_k                          (the path, every sample k ≥ 1)
                              d_p(q_k) ≥ t                             (every robot–obstacle pair p near t)
                              |q_k,j − q_k−1,j| ≤ v_j (t_k − t_k−1)    (every joint, ``Problem.limits``)
                              q_lower ≤ q_k ≤ q_upper

solved by scipy's SLSQP (``scipy.optimize.minimize``: sequential least squares with the exact gradients below) from
``STARTS`` starting trajectories, over overlapping windows of ``WINDOW`` samples (``WINDOW // 2`` apart, the
samples either side held), swept forward then backward until a sweep raises the least clearance by less than
1e-7 m (at most ``SWEEPS``): SLSQP is dense, and the whole of a 100-sample Panda path at once took 0.1 s per
iteration. Each window's level starts at its least clearance and only a solve that raises it, still on the path,
is kept, so the trajectory's least clearance never falls. The residuals and their Jacobians are Pinocchio's: the
task frame's position (``Robot.task_jacobian``, rows of the task space) and for a pose task ``log3(R_xᵀ R(q))``
with ``Jlog3 · Rᵀ · J_ω``;
the pair distances and their gradients are the harness's (coal through ``DistanceEvaluator.pair_gradient``:
``nᵀ (J_p2 − J_p1)``). Only pairs whose distance is within ``ACTIVE_MARGIN_M`` of the level enter as constraints
(the others rarely bind within one solve); a pair left out that ends below the level is added and the window
solved again (at most ``ROUNDS`` solves).

**Starts**: the path tracked by least-norm Gauss–Newton from the previous sample (start 0 the least joint motion; the
others pulled in the task's null space toward a posture drawn uniformly within the joint limits, seeded), so the
starts follow different routes around the obstacles.

**Certified**: the optimiser's trajectory is projected onto the path sample by sample (Gauss–Newton, least norm,
to 1e-12 m: the optimiser's velocity limits are ``1 − SLACK`` of the real ones, room for that projection) and
replayed through the harness (``cell.harness_series``: the same FK and coal pass as every method's cells). It counts
only if it tracks the path within ``EXACT_TRACKING_M`` (position; orientation in rad for a pose task), keeps every
joint within its limits and every step within its velocity limit. Its value is then the harness's min clearance over
samples 1 … N: a trajectory at least this good exists, so the best achievable is at least this (the plain max-min,
q0's own clearance included, at least ``min(c_0, value)``). It is a local optimum from a few starts, not a proof
of the best: a method may do better, and the report says so where one does.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.optimize import minimize

from redbench.analysis.best_achievable import Optimum, cached, velocity_limits

OBJECTIVE = "certified_min_clearance_after_q0"
STARTS = 8
SEED = 0
ACTIVE_MARGIN_M = 0.1  # a pair farther than this above the level rarely binds within one solve (rounds add it)
ROUNDS = 3  # solves per start, each adding the pairs the last one left out and ended closest
MAX_ITERATIONS = 300
WINDOW = 12  # samples optimised at once (SLSQP is dense: its cost grows with the cube of the variables)
SWEEPS = 6
SLACK = 1e-6  # the optimiser's velocity limits are (1 − SLACK) of the real ones: room for the projection
EXACT_TRACKING_M = 1e-9  # as a method's cell must track to be compared with an optimum (reporting.family_stats)
POSTURE_GAIN = 0.05  # per sample, the share of the way to the start's posture taken in the null space


@dataclass(frozen=True)
class Certified:
    """A certified achievable trajectory: ``value`` (m, its min clearance over samples 1 … N, the harness's), the
    configurations ``q`` (N+1 × nq, q[0] = q0), the harness's clearance and H_v per sample, how it tracks
    (``max_tracking_error_m``, ``max_orientation_error_rad``: NaN for a position task), its largest step over its
    velocity limit (``speed_limit_ratio`` ≤ 1), each start's certified value (NaN where the start gave no certified
    trajectory) and the velocity limits it obeyed with their source."""

    value: float
    q: np.ndarray
    clearance: np.ndarray
    h: np.ndarray
    max_tracking_error_m: float
    max_orientation_error_rad: float
    speed_limit_ratio: float
    start_values: tuple[float, ...]
    velocity_limits: np.ndarray
    limits_source: str
    seconds: float


class _Task:
    """The task residual of one sample and its Jacobian (``task_space`` rows; for a pose task position then
    ``log3(R_xᵀ R)``)."""

    def __init__(self, problem):
        self.robot, self.space = problem.robot, problem.task_space
        self.data = self.robot.model.createData()
        self.targets = [problem.sample_target(problem.samples, k) for k in range(len(problem.samples.times))]

    @property
    def rows(self) -> int:
        return 6 if self.space == "pose" else self.robot.task_dim(self.space)

    def residual(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        robot, target = self.robot, self.targets[k]
        if self.space != "pose":
            return robot.task_value(q, self.space, self.data) - target, robot.task_jacobian(q, self.space, self.data)
        placement = robot.frame_placement(q, self.data)
        error = target.rotation.T @ placement.rotation
        J = robot.task_jacobian(q, "pose", self.data)  # rows vx vy vz ωx ωy ωz, world-aligned
        rotation_rows = pin.Jlog3(error) @ placement.rotation.T @ J[3:]
        return (np.concatenate([placement.translation - target.translation, pin.log3(error)]),
                np.vstack([J[:3], rotation_rows]))

    def project(self, q: np.ndarray, k: int, tolerance: float = 1e-12, iterations: int = 50) -> np.ndarray:
        """q moved onto sample k's target by least-norm Gauss–Newton steps (unchanged in the task's null space to
        first order)."""
        q = q.copy()
        for _ in range(iterations):
            r, J = self.residual(q, k)
            if np.max(np.abs(r)) <= tolerance:
                break
            q -= np.linalg.lstsq(J, r, rcond=None)[0]
        return q


def _tracked_start(problem, task: _Task, posture: np.ndarray | None, v_max: np.ndarray) -> np.ndarray:
    """The path tracked from q0, each sample by least-norm Gauss–Newton from the last, pulled toward ``posture`` in the
    task's null space (None: the least motion) by the largest share of ``POSTURE_GAIN`` that keeps every joint's
    step within ``1 − 2 SLACK`` of its velocity limit and the joint limits (halved until it does)."""
    robot = problem.robot
    dt = np.diff(problem.samples.times)
    q = [problem.q0.copy()]
    for k in range(1, len(task.targets)):
        previous = q[-1]
        tracked = task.project(previous, k, 1e-12, 30)
        step = tracked
        if posture is not None:
            _, J = task.residual(tracked, k)
            pull = (np.eye(robot.nq) - np.linalg.pinv(J) @ J) @ (POSTURE_GAIN * (posture - tracked))
            reach = (1 - 2 * SLACK) * v_max * dt[k - 1]
            for _ in range(20):
                candidate = task.project(tracked + pull, k, 1e-12, 30)
                if np.all(np.abs(candidate - previous) <= reach) and robot.within_limits(candidate):
                    step = candidate
                    break
                pull = 0.5 * pull
        q.append(step)
    return np.array(q)


class _Block:
    """The SLSQP programme of the module docstring over the samples ``lo … hi − 1`` (1-based, q0 is sample 0) with
    the configurations either side of them held (``q[lo − 1]``, and ``q[hi]`` where hi ≤ N), for its set of active
    pairs per sample; evaluations cached per x (SLSQP asks for values and Jacobians at the same point)."""

    def __init__(self, problem, task: _Task, Q: np.ndarray, lo: int, hi: int, active: list[np.ndarray],
                 v_max: np.ndarray, evaluator):
        self.problem, self.task, self.active, self.evaluator = problem, task, active, evaluator
        self.nq, self.lo, self.n = problem.robot.nq, lo, hi - lo
        dt = np.diff(problem.samples.times)
        steps = self.n + (1 if hi < len(Q) else 0)  # into each variable sample, and out of the last if held after
        self.reach = ((1 - SLACK) * v_max[None, :] * dt[lo - 1:lo - 1 + steps, None]).ravel()
        size = self.n * self.nq + 1
        # the steps (q_k − q_k−1) = D x + d, the held neighbours in d
        D = np.zeros((steps * self.nq, size))
        eye = np.eye(self.nq)
        for i in range(steps):
            if i < self.n:
                D[i * self.nq:(i + 1) * self.nq, i * self.nq:(i + 1) * self.nq] = eye
            if i:
                D[i * self.nq:(i + 1) * self.nq, (i - 1) * self.nq:i * self.nq] = -eye
        self.D, self.d = D, np.zeros(steps * self.nq)
        self.d[:self.nq] = -Q[lo - 1]
        if steps > self.n:
            self.d[-self.nq:] = Q[hi]
        self._cache: dict[bytes, tuple] = {}

    def _evaluate(self, x: np.ndarray):
        key = x.tobytes()
        if key not in self._cache:
            self._cache = {}
            Q, t = x[:-1].reshape(self.n, self.nq), x[-1]
            rows = self.task.rows
            eq, eq_jac = [], np.zeros((self.n * rows, len(x)))
            clear, clear_jac = [], []
            for i in range(self.n):
                r, J = self.task.residual(Q[i], self.lo + i)
                eq.append(r)
                eq_jac[i * rows:(i + 1) * rows, i * self.nq:(i + 1) * self.nq] = J
                if len(self.active[i]):
                    raw = self.evaluator.raw_distances(Q[i])
                    for p in self.active[i]:
                        row = np.zeros(len(x))
                        row[i * self.nq:(i + 1) * self.nq] = self.evaluator.pair_gradient(Q[i], int(p))
                        row[-1] = -1.0
                        clear.append(raw[p] - t)
                        clear_jac.append(row)
            self._cache[key] = (np.concatenate(eq), eq_jac, np.array(clear), np.array(clear_jac).reshape(-1, len(x)))
        return self._cache[key]

    def solve(self, Q: np.ndarray, level: float) -> tuple[np.ndarray, float]:
        """SLSQP from the block's configurations ``Q`` (n × nq) and ``level``: the block's new configurations and
        level."""
        robot = self.problem.robot
        x0 = np.concatenate([Q.ravel(), [level]])
        bounds = list(zip(robot.q_lower, robot.q_upper)) * self.n + [(-1.0, 10.0)]
        constraints = [
            {"type": "eq", "fun": lambda x: self._evaluate(x)[0], "jac": lambda x: self._evaluate(x)[1]},
            {"type": "ineq", "fun": lambda x: np.concatenate([self.reach - (self.D @ x + self.d),
                                                              self.reach + (self.D @ x + self.d)]),
             "jac": lambda x: np.vstack([-self.D, self.D])},
        ]
        if any(len(a) for a in self.active):
            constraints.append({"type": "ineq", "fun": lambda x: self._evaluate(x)[2],
                                "jac": lambda x: self._evaluate(x)[3]})
        gradient = np.zeros(len(x0))
        gradient[-1] = -1.0
        result = minimize(lambda x: -x[-1], x0, jac=lambda x: gradient, method="SLSQP", bounds=bounds,
                          constraints=constraints, options={"maxiter": MAX_ITERATIONS, "ftol": 1e-12})
        return result.x[:-1].reshape(self.n, self.nq), float(result.x[-1])


def _active_pairs(evaluator, Q: np.ndarray, level: float, extra: list[set]) -> list[np.ndarray]:
    """Per sample, the pairs whose distance is within ``ACTIVE_MARGIN_M`` of ``level``, and ``extra``'s."""
    active = []
    for k, q in enumerate(Q):
        raw = evaluator.raw_distances(q)
        chosen = set(np.flatnonzero(raw <= level + ACTIVE_MARGIN_M).tolist()) | extra[k]
        active.append(np.array(sorted(chosen), dtype=int))
    return active


def _improve_block(problem, task: _Task, Q: np.ndarray, lo: int, hi: int, v_max: np.ndarray, evaluator) -> None:
    """Raise the least clearance of samples lo … hi − 1 of the trajectory ``Q`` (N+1 × nq, changed in place where
    it improved and the result still tracks): solved again with the pairs a solve left out and ended below its
    level, up to ``ROUNDS`` times."""
    block = Q[lo:hi]
    level = min(evaluator.clearance(q) for q in block)
    extra = [set() for _ in block]
    for _ in range(ROUNDS):
        active = _active_pairs(evaluator, block, level, extra)
        new, new_level = _Block(problem, task, Q, lo, hi, active, v_max, evaluator).solve(block, level)
        tracked = all(np.max(np.abs(task.residual(q, lo + i)[0])) <= 1e-8 for i, q in enumerate(new))
        reached = min(evaluator.clearance(q) for q in new)
        if tracked and reached > level + 1e-12:
            block, level = new, reached
        missed = False
        for i, q in enumerate(new):  # a pair left out that ended below the solve's level: add it, solve again
            low = set(np.flatnonzero(evaluator.raw_distances(q) < new_level - 1e-9).tolist()) - set(active[i].tolist())
            if low:
                extra[i] |= low
                missed = True
        if not missed:
            break
    Q[lo:hi] = block


def _blocks(samples: int) -> list[tuple[int, int]]:
    """The overlapping windows ``[lo, hi)`` of ``WINDOW`` samples, ``WINDOW // 2`` apart, that cover samples
    1 … samples − 1 (one window where they fit in it)."""
    if samples - 1 <= WINDOW:
        return [(1, samples)]
    starts = list(range(1, samples - WINDOW, WINDOW // 2)) + [samples - WINDOW]
    return [(lo, lo + WINDOW) for lo in starts]


def certify(problem, q: np.ndarray, v_max: np.ndarray, task: _Task | None = None) -> dict | None:
    """``q`` (N+1 × nq) projected onto the path and replayed through the harness: its figures where it tracks within
    ``EXACT_TRACKING_M``, keeps the joint limits and every step within ``v_max``; else None."""
    from redbench.running.cell import harness_series
    from redbench.running.simulate import Trajectory

    task = task or _Task(problem)
    q = np.vstack([problem.q0, *(task.project(q[k], k) for k in range(1, len(q)))])
    robot = problem.robot
    n = len(q)
    series = harness_series(problem, Trajectory(problem.samples, q, np.zeros(n)), np.zeros(n))
    columns = 2 if problem.task_space == "xy" else 3
    error = float(np.max(np.linalg.norm((series.end_point - problem.samples.points)[1:, :columns], axis=1)))
    turn = float("nan") if series.orientation_error is None else float(np.max(series.orientation_error[1:]))
    speed = float(np.max(np.abs(np.diff(q, axis=0)) / (v_max[None, :] * np.diff(problem.samples.times)[:, None])))
    within = all(robot.within_limits(row) for row in q)
    if not (error <= EXACT_TRACKING_M and (turn != turn or turn <= EXACT_TRACKING_M) and speed <= 1.0 and within):
        return None
    return {"value": float(series.clearance[1:].min()), "q": q, "clearance": series.clearance, "h": series.h,
            "error": error, "turn": turn, "speed": speed}


def certified_bound(problem, starts: int = STARTS, seed: int = SEED) -> Certified:
    """The best certified trajectory from ``starts`` starting trajectories (module docstring), each improved window by
    window (forward then backward sweeps, until a sweep raises the least clearance by less than 1e-7 m, at most
    ``SWEEPS``); ``value`` NaN where none certified."""
    begin = time.perf_counter()
    robot = problem.robot
    v_max, source = velocity_limits(problem)
    task = _Task(problem)
    rng = np.random.default_rng(seed)
    postures = [None] + [rng.uniform(robot.q_lower, robot.q_upper) for _ in range(starts - 1)]
    evaluator = problem.distances()
    windows = _blocks(len(task.targets))
    best, values = None, []
    for posture in postures:
        Q = _tracked_start(problem, task, posture, v_max)
        before = min(evaluator.clearance(q) for q in Q[1:])
        for sweep in range(SWEEPS):
            for lo, hi in (windows if sweep % 2 == 0 else windows[::-1]):
                _improve_block(problem, task, Q, lo, hi, v_max, evaluator)
            after = min(evaluator.clearance(q) for q in Q[1:])
            if after < before + 1e-7:
                break
            before = after
        found = certify(problem, Q, v_max, task)
        values.append(float("nan") if found is None else found["value"])
        if found is not None and (best is None or found["value"] > best["value"]):
            best = found
    seconds = time.perf_counter() - begin
    if best is None:
        return Certified(float("nan"), np.zeros((0, robot.nq)), np.zeros(0), np.zeros(0), float("nan"),
                         float("nan"), float("nan"), tuple(values), v_max, source, seconds)
    return Certified(best["value"], best["q"], best["clearance"], best["h"], best["error"], best["turn"],
                     best["speed"], tuple(values), v_max, source, seconds)


def certified_optimum(problem, starts: int = STARTS) -> Optimum:
    """:func:`certified_bound` from ``starts`` starts as the store keeps an optimum (objective ``OBJECTIVE``;
    ``grid`` the number of starts, ``bound`` NaN: it is a lower bound on the best, not the best), kept on disk per
    scene content, this module's source and the starts (``best_achievable.cached``)."""

    def compute() -> Optimum:
        found = certified_bound(problem, starts)
        return Optimum(OBJECTIVE, found.value, len(found.start_values), float("nan"), found.q, found.clearance,
                       found.h, found.velocity_limits, found.limits_source)

    return cached(problem, OBJECTIVE, compute, module=__file__, settings=f"starts={starts}")
