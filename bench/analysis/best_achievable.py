"""The best achievable trajectory on a 1-D self-motion manifold, by dynamic programming over a θs grid, and a
method's gap to it.

Where the task leaves one degree of redundancy (the planar 3R, the window manipulator, the Panda's full pose
with q7, the UR5 on its rail) every configuration that tracks sample k exactly is ``q = G(x_k, θs, b)``; on
q0's branch b, from q0 (k = 0), over a grid θ_1 … θ_M spanning the self-motion joint's limits:

* states (k, i): ``q_k,i = G(x_k, θ_i, b)`` where it is feasible and within the joint limits (``near`` the
  same grid point's configuration at the previous sample, so equivalent angles follow one another), over the
  grid and the feasibility boundaries between its points (found by bisection: the optimum often lies on one,
  a stretched arm or a joint at its limit);
* a transition (k − 1, i') → (k, i) is allowed when every joint's step obeys its velocity limit,
  ``|q_k,i − q_k−1,i'|_j ≤ v_j (t_k − t_k−1)`` (the robot's published limits as the scene tightens them,
  else its URDF's; ``Problem.limits``); a joint whose ±π limits only write a full turn (the paper's planar
  robots, ``Robot.full_turn_joints``) is read modulo 2π: its step the short way round, so a periodic θs also
  steps from one end of its grid to the other (θs ± 2π: windows about each), and the optimum's angles are
  unwrapped into one continuous trajectory from q0;
* **max-min clearance**: ``V_k(i) = min(c_k,i, max_{i'} V_k−1(i'))`` over allowed i', c the harness's coal
  clearance (``DistanceEvaluator.measure``), the best value ``max_i V_N(i)``;
* **max-min clearance after q0** (``max_min_clearance_after_q0``): the same over the samples k = 1 … N, q0's own
  clearance left out (``V_1(i) = c_1,i``). Every method starts at q0, so where q0 is the closest approach (S1
  and S2) the plain max-min is q0's clearance, the same for every method, and its gap cannot separate them;
  after q0 it is decided by what the methods choose;
* **least criterion**: ``W_k(i) = H_k,i + min_{i'} W_k−1(i')``, H_v of Eq. 5 at the harness's d_min,
  summed over the samples k = 0 … N, the best value ``min_i W_N(i)`` (H_v at q0, the same for every method, is
  its first term: the reports give Σ H_v after q0 beside it).

**Sensitivity to the limits.** Every transition obeys the velocity limits; where a robot's are assumed, not
published (the planar robots'), ``limit_scale`` solves the same programme at a fraction of them
(``redbench best`` stores 0.2 and 0.5 of them beside, as ``OBJECTIVE@0.2``: 2 and 5 rad/s on the planar 3R), so a
report shows how the optima and the gaps move with the assumption.

The first grid resolves the self-motion joint's largest step: its spacing is at most half of
``min_k v_s (t_k − t_k−1)`` (at least ``START_GRID`` values); a coarser grid cannot move θs by less than a whole
spacing and misses narrow corridors. It is refined by inserting the midpoints (M → 2M − 1 values, each level
holding the last, whose states it reuses, up to ``MAX_GRID``) until each of the last two refinements changed
the optimum by less than the tolerance (1 % of the value, or 0.1 mm of clearance: one agreement is not enough,
two coarse grids can miss the same narrow corridor); ``bound`` is the last change, printed beside the optimum.
It is a convergence estimate, not a proof. It knows the whole path in advance: it is a yardstick, not a method.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from redbench.robots.base import configurations, self_motion_bounds, self_motion_dimension
from redbench.robots.planar_geometry import wrap_angles

START_GRID = 100
MAX_GRID = 3200
AGREEMENTS = 2  # converged when each of the last two refinements changed the optimum by less than the tolerance
CLEARANCE_TOLERANCE_M = 1e-4
RELATIVE_TOLERANCE = 0.01
OBJECTIVES = ("max_min_clearance", "max_min_clearance_after_q0", "least_criterion")
CLEARANCE_OBJECTIVES = ("max_min_clearance", "max_min_clearance_after_q0")


@dataclass(frozen=True)
class Optimum:
    """The best achievable value of one objective on a grid of ``grid`` points: ``value`` (m of clearance, or
    Σ H_v), the configurations ``q`` (N+1 × nq), their clearance and H_v per sample, ``bound`` (the change
    from the previous grid level; NaN at the first) and the velocity limits it obeyed."""

    objective: str
    value: float
    grid: int
    bound: float
    q: np.ndarray
    clearance: np.ndarray
    h: np.ndarray
    velocity_limits: np.ndarray
    limits_source: str


class NotAvailable(Exception):
    """The scene's task leaves no 1-D analytic self-motion manifold: no best achievable here."""


def periodic_joints(robot) -> np.ndarray:
    """Per joint, whether its angle is read modulo 2π: the robot's ``full_turn_joints``, revolute joints whose ±π
    limits only write a full turn where the source gives none (the paper's planar robots; a real arm's limits, the
    UR5's ±π elbow, stay limits). Such a joint may pass ±π (the stepwise method's θ1 does, on the circle of its
    feasible interval); the programme lets it, and measures its steps modulo 2π."""
    names = set(getattr(robot, "full_turn_joints", ()))
    return np.array([name in names for name in robot.joint_names], bool)


def joint_steps(robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|b − a|`` per joint (broadcast), the short way round for :func:`periodic_joints`."""
    step = b - a
    return np.abs(np.where(periodic_joints(robot), wrap_angles(step), step))


def velocity_limits(problem, scale: float = 1.0) -> tuple[np.ndarray, str]:
    """The per-joint velocity limits the optimum obeys (SI), ``scale`` times the robot's (or the scene's), and
    where they come from."""
    limits = getattr(problem, "limits", None)
    if limits is not None and limits.velocity is not None:
        v, source = np.asarray(limits.velocity, float), limits.sources.get("velocity", "robot limits file")
    else:
        v, source = np.asarray(problem.robot.v_max, float), "the URDF's velocity limits"
    return (v, source) if scale == 1.0 else (scale * v, f"{scale:g} × {source}")


def scaled_objective(objective: str, scale: float) -> str:
    """The stored name of an objective solved at ``scale`` times the velocity limits: itself at 1, else
    ``OBJECTIVE@SCALE``."""
    return objective if scale == 1.0 else f"{objective}@{scale:g}"


def objective_scale(name: str) -> float:
    """The limit scale of a stored objective's name (``scaled_objective``'s inverse; 1 without a suffix)."""
    return float(name.split("@")[1]) if "@" in name else 1.0


def assumed_limits(problem) -> bool:
    """Whether the velocity limits the optimum obeys are assumed, not published (their source says so)."""
    return "assumed" in velocity_limits(problem)[1]


SECTIONS, SECTION_ROUNDS = 64, 9  # a feasibility boundary between two grid points, found to spacing / 64^9 (2^-54)


class Landscape:
    """The DP's states on one grid of θs: per sample k ≥ 1, the configuration ``G(x_k, θ_i, b)`` of every grid
    value (NaN where infeasible or outside the joint limits), its clearance and H_v, computed for all values at
    once by the manifold's vectorised ``configurations`` where it has one; and the feasibility boundaries between
    neighbouring values. :meth:`refined` inserts the midpoints and reuses every state already computed, so the
    grid levels of :func:`converged` (M, 2M − 1, 4M − 3, …: each holds the last) and both objectives share one
    evaluation of each configuration."""

    def __init__(self, problem, manifold, branch: int, grid: np.ndarray, parent: Landscape | None = None):
        self.problem, self.manifold, self.branch = problem, manifold, branch
        self.grid = np.asarray(grid, float)
        robot = problem.robot
        self.targets = parent.targets if parent else [problem.sample_target(problem.samples, k)
                                                      for k in range(1, len(problem.samples.times))]
        self.evaluator = parent.evaluator if parent else problem.distances()
        self.lower, self.upper = robot.q_lower - 1e-12, robot.q_upper + 1e-12  # Robot.within_limits' tolerance
        self.periodic = periodic_joints(robot)  # no limit to check: any angle is one within them, modulo 2π
        if parent is None:
            self.q, self.clearance, self.h = self._chains(self.grid)
        else:  # the parent's values sit at the even indices; only the midpoints are new
            fresh = self._chains(self.grid[1::2])
            self.q, self.clearance, self.h = [], [], []
            for old, new, out in zip((parent.q, parent.clearance, parent.h), fresh, (self.q, self.clearance, self.h)):
                for a, b in zip(old, new):
                    merged = np.empty((len(self.grid), *a.shape[1:]))
                    merged[0::2], merged[1::2] = a, b
                    out.append(merged)
        self._states = None
        self._parent = parent  # whose feasibility boundaries this grid reuses where they fall in its brackets
        self._boundaries: dict[int, tuple] = {}
        self._transitions: dict[tuple, tuple] = {}

    def refined(self) -> Landscape:
        """This grid with the midpoint of every two neighbours added (2M − 1 values)."""
        grid = np.empty(2 * len(self.grid) - 1)
        grid[0::2], grid[1::2] = self.grid, 0.5 * (self.grid[:-1] + self.grid[1:])
        return Landscape(self.problem, self.manifold, self.branch, grid, parent=self)

    def _solve(self, target, thetas: np.ndarray, near: np.ndarray) -> np.ndarray:
        """Configurations at ``thetas`` (rows of NaN where infeasible or outside the joint limits)."""
        q = configurations(self.manifold, target, thetas, self.branch, near)
        q[~np.all((q >= self.lower) & (q <= self.upper) | self.periodic, axis=1)] = np.nan
        return q

    def _measure(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Clearance (m, −∞ where infeasible) and H_v (Eq. 5 at the harness's d_min, +∞ where infeasible) per row."""
        criterion = self.problem.criterion.value
        clearance, h = np.full(len(q), -np.inf), np.full(len(q), np.inf)
        for i in np.flatnonzero(np.isfinite(q[:, 0])):
            d_min, clearance[i] = self.evaluator.dmin_and_clearance(q[i])
            h[i] = criterion(d_min)
        return clearance, h

    def _chains(self, thetas: np.ndarray) -> tuple[list, list, list]:
        """Each value's configuration sample by sample, ``near`` its own configuration at the last sample where
        it was feasible (q0 before the first), so equivalent angles follow one another."""
        near = np.tile(self.problem.q0, (len(thetas), 1))
        qs, clearances, hs = [], [], []
        for target in self.targets:
            q = self._solve(target, thetas, near)
            clearance, h = self._measure(q)
            feasible = np.isfinite(q[:, 0])
            near = np.where(feasible[:, None], q, near)
            qs.append(q)
            clearances.append(clearance)
            hs.append(h)
        return qs, clearances, hs

    def states(self):
        """Per sample k ≥ 1: θs values (the grid and the feasibility boundaries between its values, each found
        by bisection from its feasible side), their configurations (NaN rows where infeasible), clearance and
        H_v; and q0's clearance and H_v."""
        if self._states is not None:
            return self._states
        thetas, qs, clearances, hs = [], [], [], []
        for k in range(len(self.targets)):
            theta_b, q_b, c_b, h_b = self._boundaries_at(k)
            theta = np.concatenate([self.grid, theta_b])
            order = np.argsort(theta, kind="stable")
            thetas.append(theta[order])
            qs.append(np.concatenate([self.q[k], q_b])[order])
            clearances.append(np.concatenate([self.clearance[k], c_b])[order])
            hs.append(np.concatenate([self.h[k], h_b])[order])
        d0, c0, _ = self.evaluator.measure(self.problem.q0, self.problem.robot.task_frame_id, np.zeros(3))
        self._states = thetas, qs, clearances, hs, (c0, self.problem.criterion.value(d0))
        return self._states

    def transitions(self, k: int, s: int | None, v_max: np.ndarray, dt: float) -> list[tuple]:
        """The allowed steps into sample k + 1's states (index k of :meth:`states`) from sample k's, as parts
        ``(columns, candidates, allowed)``: for the states ``columns`` (None: all m), ``candidates`` (W × their
        count, sample k's state indices in the order of a :func:`_predecessor_window`, W its widest) and
        ``allowed`` (inside the window and every joint within ``v_max dt``, a periodic joint's step the short way
        round). One part, or where θs is a periodic joint two more, its windows about θs ± 2π (only the states
        near the grid's ends have any). The same for every objective at these limits, so computed once."""
        key = (k, v_max.tobytes(), dt)
        if key not in self._transitions:
            thetas, q = self.states()[:2]
            turns = (0.0, 2 * np.pi, -2 * np.pi) if s is not None and self.periodic[s] else (0.0,)
            reach = v_max * dt + 1e-12
            parts = []
            for turn in turns:
                low, high, order = _predecessor_window(thetas, q, k, s, v_max, dt, turn)
                columns = None if turn == 0.0 else np.flatnonzero(high > low)
                if columns is not None:
                    if not len(columns):
                        continue
                    low, high = low[columns], high[columns]
                offsets = np.arange(int(np.max(high - low, initial=0)))[:, None]
                candidates = order[np.minimum(low[None, :] + offsets, len(thetas[k - 1]) - 1)]
                allowed = low[None, :] + offsets < high[None, :]
                here = q[k] if columns is None else q[k][columns]
                for joint in range(q[k].shape[1]):  # joint by joint: no W × m × nq temporary
                    step = here[:, joint][None, :] - q[k - 1][:, joint][candidates]
                    if self.periodic[joint]:
                        step = wrap_angles(step)  # the short way round
                    allowed &= np.abs(step) <= reach[joint]
                parts.append((columns, candidates, allowed))
            self._transitions[key] = parts
        return self._transitions[key]

    def _boundaries_at(self, k: int):
        """The feasibility boundaries at sample k between neighbouring grid values, all at once: each bracket
        [inside, outside] is cut into ``SECTIONS`` parts per round (``SECTION_ROUNDS`` rounds, finer than 50
        halvings) and narrowed to the part where feasibility first fails, seen from its feasible side. A refined
        grid reuses its parent's boundary (its θs, configuration, clearance and H_v) in the bracket it falls in
        and searches only the brackets without one; a reused state is a feasible configuration like any other."""
        if k not in self._boundaries:
            self._boundaries[k] = self._find_boundaries(k)
        return self._boundaries[k]

    def _find_boundaries(self, k: int):
        """:meth:`_boundaries_at` computed: the parent's boundaries kept where they fall in one of this grid's
        brackets with a feasibility change, the other brackets searched."""
        feasible = np.isfinite(self.q[k][:, 0])
        change = np.flatnonzero(feasible[:-1] != feasible[1:])
        kept = None
        if self._parent is not None and len(change):
            theta_p, q_p, c_p, h_p = self._parent._boundaries_at(k)
            bracket = np.clip(np.searchsorted(self.grid, theta_p, "right") - 1, 0, len(self.grid) - 2)
            reuse = np.isin(bracket, change)
            kept = theta_p[reuse], q_p[reuse], c_p[reuse], h_p[reuse]
            change = np.setdiff1d(change, bracket[reuse])
        found = self._searched_boundaries(k, change, feasible)
        if kept is None:
            return found
        return tuple(np.concatenate([a, b]) for a, b in zip(kept, found))

    def _searched_boundaries(self, k: int, change: np.ndarray, feasible: np.ndarray):
        """The boundaries in the brackets ``change`` (left indices) at sample k, by sectioning."""
        inside_first = feasible[change]
        inside = np.where(inside_first, self.grid[change], self.grid[change + 1])
        outside = np.where(inside_first, self.grid[change + 1], self.grid[change])
        base = np.where(inside_first[:, None], self.q[k][change], self.q[k][change + 1])
        target, fractions = self.targets[k], np.arange(1, SECTIONS) / SECTIONS
        for _ in range(SECTION_ROUNDS if len(change) else 0):
            points = inside[:, None] + (outside - inside)[:, None] * fractions[None, :]  # bracket × (SECTIONS − 1)
            ok = np.isfinite(self._solve(target, points.ravel(), np.repeat(base, SECTIONS - 1, axis=0))[:, 0])
            ok = ok.reshape(points.shape)
            first_bad = np.where(ok.all(axis=1), SECTIONS - 1, np.argmin(ok, axis=1))  # index of the first failure
            rows = np.arange(len(inside))
            new_outside = np.where(first_bad < SECTIONS - 1, points[rows, np.minimum(first_bad, SECTIONS - 2)], outside)
            inside = np.where(first_bad > 0, points[rows, np.maximum(first_bad - 1, 0)], inside)
            outside = new_outside
        q = self._solve(target, inside, base)
        keep = np.isfinite(q[:, 0])
        clearance, h = self._measure(q[keep])
        return inside[keep], q[keep], clearance, h


def _states(problem, manifold, branch: int, grid: np.ndarray):
    """:meth:`Landscape.states` on ``grid``."""
    return Landscape(problem, manifold, branch, grid).states()


def _joint_of(manifold) -> int | None:
    """The index of the joint θs is, or None where θs is not a joint (the iiwa's arm angle)."""
    return manifold.self_motion[0] if len(manifold.self_motion) == 1 else None


def _landscape(problem, grid_points: int) -> tuple[Landscape, int | None]:
    """A landscape of ``grid_points`` values spanning θs's range (the self-motion joint's limits, or the
    manifold's coordinate bounds), and that joint's index (None where θs is not a joint)."""
    robot = problem.robot
    manifold = robot.manifold(problem.task_space)
    if manifold is None or self_motion_dimension(manifold) != 1:
        raise NotAvailable(f"{problem.name}: no 1-D analytic self-motion manifold for the {problem.task_space} task")
    low, high = self_motion_bounds(manifold, robot.q_lower, robot.q_upper)
    grid = np.linspace(low, high, grid_points)
    return Landscape(problem, manifold, manifold.branch_of(problem.q0), grid), _joint_of(manifold)


def solve(problem, objective: str, grid_points: int, landscape: Landscape | None = None,
          limit_scale: float = 1.0) -> Optimum:
    """The dynamic programme of the module docstring on ``grid_points`` values of θs (and the feasibility
    boundaries between them), or on ``landscape``'s grid where given, within ``limit_scale`` times the velocity
    limits."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r}; valid: {', '.join(OBJECTIVES)}")
    robot = problem.robot
    if landscape is None:
        landscape, s = _landscape(problem, grid_points)
    else:
        s = _joint_of(landscape.manifold)
    grid_points = len(landscape.grid)
    v_max, source = velocity_limits(problem, limit_scale)
    times = problem.samples.times
    thetas, q, clearance, h, (c0, h0) = landscape.states()
    n = len(times)
    maximise = objective in CLEARANCE_OBJECTIVES
    worst = -np.inf if maximise else np.inf
    # k = 1: from q0 itself (whose clearance counts in the plain max-min only)
    step = np.all(joint_steps(robot, problem.q0, q[0]) <= v_max * (times[1] - times[0]) + 1e-12, axis=1)
    first = {"max_min_clearance": np.minimum(c0, clearance[0]), "max_min_clearance_after_q0": clearance[0]}
    value = np.where(step, first[objective] if maximise else h0 + h[0], worst)
    backs = []
    for k in range(1, n - 1):  # states of sample k + 1 from those of sample k
        dt = times[k + 1] - times[k]
        m = len(thetas[k])
        carried, best_prev = np.full(m, worst), np.zeros(m, dtype=int)
        for columns, candidates, allowed in landscape.transitions(k, s, v_max, dt):
            if not len(candidates):
                continue
            values = np.where(allowed & np.isfinite(value[candidates]), value[candidates], worst)
            pick = np.argmax(values, axis=0) if maximise else np.argmin(values, axis=0)  # the first best, in order
            rows = np.arange(values.shape[1])
            got, prev = values[pick, rows], candidates[pick, rows]
            where = slice(None) if columns is None else columns
            better = got > carried[where] if maximise else got < carried[where]  # an earlier part wins a tie
            carried[where] = np.where(better, got, carried[where])
            best_prev[where] = np.where(better, prev, best_prev[where])
        backs.append(best_prev)
        value = np.minimum(carried, clearance[k]) if maximise else carried + h[k]
        value = np.where(np.isfinite(carried) & np.isfinite(q[k][:, 0]), value, worst)
    end = int(np.argmax(value) if maximise else np.argmin(value))
    if not np.isfinite(value[end]):
        return Optimum(objective, float("nan"), grid_points, float("nan"), np.zeros((0, robot.nq)), np.zeros(0),
                       np.zeros(0), v_max, source)
    path = [end]
    for back in reversed(backs):
        path.append(int(back[path[-1]]))
    path.reverse()  # state indices at samples 1 … N
    qs = np.vstack([problem.q0, *(q[k][i] for k, i in enumerate(path))])
    periodic = periodic_joints(robot)  # θ and θ ± 2π are one state: the trajectory as one continuous angle from q0
    qs[:, periodic] = np.unwrap(qs[:, periodic], axis=0)
    cs = np.array([c0, *(clearance[k][i] for k, i in enumerate(path))])
    hs = np.array([h0, *(h[k][i] for k, i in enumerate(path))])
    return Optimum(objective, float(value[end]), grid_points, float("nan"), qs, cs, hs, v_max, source)


def _predecessor_window(thetas, q, k: int, s: int | None, v_max: np.ndarray, dt: float, turn: float = 0.0):
    """For each state of sample k + 1 the range ``[low, high)`` of sample k's states, in the order ``order``,
    that can be allowed: those within ``v_j dt`` in one joint j, a necessary condition of the step limit. Where
    θs is joint s, j = s and the order is the θs grid's own (about θs + ``turn``: a periodic joint's ±2π); else
    (the arm angle) the joint whose windows are the narrowest, the states sorted by it (infeasible ones, NaN, last
    and never inside a window)."""
    if s is not None:
        reach = v_max[s] * dt + 1e-12
        low = np.searchsorted(thetas[k - 1], thetas[k] + turn - reach, "left")
        high = np.searchsorted(thetas[k - 1], thetas[k] + turn + reach, "right")
        return low, high, np.arange(len(thetas[k - 1]))
    best = None
    for joint in range(q[k].shape[1]):
        order = np.argsort(q[k - 1][:, joint], kind="stable")  # NaN sorts last
        values = q[k - 1][order, joint]
        values = values[: int(np.count_nonzero(np.isfinite(values)))]
        reach = v_max[joint] * dt + 1e-12
        here = np.nan_to_num(q[k][:, joint], nan=np.inf)
        low = np.searchsorted(values, here - reach, "left")
        high = np.searchsorted(values, here + reach, "right")
        width = int(np.max(high - low, initial=0))
        if best is None or width < best[0]:
            best = (width, low, high, order)
    return best[1], best[2], best[3]


def grid_levels(start: int = START_GRID, largest: int = MAX_GRID) -> list[int]:
    """The grid sizes :func:`converged` tries: ``start`` and each level with the midpoints added (2M − 1),
    up to ``largest``."""
    levels = [min(start, largest)]
    while 2 * levels[-1] - 1 <= largest:
        levels.append(2 * levels[-1] - 1)
    return levels


def first_grid(problem, start: int = START_GRID, largest: int = MAX_GRID, limit_scale: float = 1.0) -> int:
    """The first grid's size: ``start``, or more where its spacing would exceed half the self-motion joint's
    smallest per-sample step ``v_s Δt`` (at most ``largest``), at ``limit_scale`` times the velocity limits."""
    manifold = problem.robot.manifold(problem.task_space)
    if manifold is None or self_motion_dimension(manifold) != 1:
        return start
    s = _joint_of(manifold)
    v_max, _ = velocity_limits(problem, limit_scale)
    # θs not a joint (the arm angle): the slowest joint's step, a heuristic (|dq/dψ| is about 1 on the iiwa)
    step = float((v_max[s] if s is not None else np.min(v_max)) * np.min(np.diff(problem.samples.times)))
    low, high = self_motion_bounds(manifold, problem.robot.q_lower, problem.robot.q_upper)
    span = float(high - low)
    needed = int(np.ceil(2 * span / step)) + 1 if step > 0 else largest
    return int(min(max(start, needed), largest))


def converged(problem, objective: str, start: int | None = None, largest: int = MAX_GRID,
              landscapes: list | None = None, limit_scale: float = 1.0) -> Optimum:
    """:func:`solve` on the grids of :func:`grid_levels` until two levels agree within the tolerance (or
    ``largest`` is reached), from :func:`first_grid` points unless ``start`` is given, within ``limit_scale``
    times the velocity limits; the result carries the last change as its ``bound``. ``landscapes`` (a list,
    filled level by level) lets another objective at the same first grid reuse the first one's states."""
    landscapes = [] if landscapes is None else landscapes
    start = first_grid(problem, largest=largest, limit_scale=limit_scale) if start is None else start
    if landscapes and len(landscapes[0].grid) != start:
        landscapes = []  # another first grid (other limits): other states

    def level(i: int) -> Landscape:
        while len(landscapes) <= i:
            landscapes.append(_landscape(problem, start)[0] if not landscapes else landscapes[-1].refined())
        return landscapes[i]

    levels = grid_levels(start, largest)
    values = [solve(problem, objective, levels[0], level(0), limit_scale)]
    for i in range(1, len(levels)):
        values.append(solve(problem, objective, levels[i], level(i), limit_scale))
        changes = [abs(a.value - b.value) for a, b in zip(values[-1 - AGREEMENTS:-1], values[-AGREEMENTS:])]
        if len(changes) < AGREEMENTS:
            continue
        tolerance = max(RELATIVE_TOLERANCE * abs(values[-1].value),
                        CLEARANCE_TOLERANCE_M if objective in CLEARANCE_OBJECTIVES else 0.0)
        if max(changes) <= tolerance:
            break
    if len(values) == 1:
        return values[0]
    bound = abs(values[-1].value - values[-2].value)
    return Optimum(**{**values[-1].__dict__, "bound": bound})


def _cache_path(problem, objective: str, limit_scale: float = 1.0, module: str = __file__,
                settings: str = "") -> Path | None:
    """The disk cache file of a scene's optimum: keyed by the scene's content, the objective, the velocity
    limits, the sources the draw of states depends on (``redbench.problem``, ``redbench.robots``, the source
    file ``module`` that computes it, the library versions) and the computation's ``settings``; None when the
    cache is off (``REDBENCH_CACHE_DIR=""``)."""
    from redbench.problem.families import cache_dir, generator_digest

    folder = cache_dir()
    if folder is None:
        return None
    v_max, _ = velocity_limits(problem, limit_scale)
    digest = hashlib.sha256()
    for part in (problem.scene.content, objective.encode(), v_max.tobytes(), generator_digest().encode(),
                 Path(module).read_bytes(), settings.encode()):
        digest.update(hashlib.sha256(part).digest())
    return folder.parent / "optimum" / f"{digest.hexdigest()[:24]}.json"


def cached(problem, objective: str, compute, limit_scale: float = 1.0, module: str = __file__,
           settings: str = "") -> Optimum:
    """The Optimum ``compute()`` returns, kept on disk per scene content, objective, limits, ``module``'s source and
    ``settings`` (a second report reads it back in milliseconds; a damaged file is computed again)."""
    path = _cache_path(problem, objective, limit_scale, module, settings)
    if path is not None and path.is_file():
        try:
            data = json.loads(path.read_text())
            return Optimum(objective, data["value"], data["grid"], data["bound"], np.array(data["q"], float),
                           np.array(data["clearance"], float), np.array(data["h"], float),
                           np.array(data["velocity_limits"], float), data["limits_source"])
        except (OSError, ValueError, KeyError):
            pass
    optimum = compute()
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(".partial")
        partial.write_text(json.dumps({
            "value": optimum.value, "grid": optimum.grid, "bound": optimum.bound, "q": optimum.q.tolist(),
            "clearance": optimum.clearance.tolist(), "h": optimum.h.tolist(),
            "velocity_limits": optimum.velocity_limits.tolist(), "limits_source": optimum.limits_source}))
        partial.replace(path)
    return optimum


def best_achievable(problem, objective: str, landscapes: list | None = None, limit_scale: float = 1.0) -> Optimum:
    """:func:`converged`, kept on disk per scene content (:func:`cached`); ``landscapes`` as there, shared by the
    objectives of one scene; within ``limit_scale`` times the velocity limits."""
    return cached(problem, objective, lambda: converged(problem, objective, landscapes=landscapes,
                                                        limit_scale=limit_scale), limit_scale)
