"""Metrics of a run, computed by the harness from the stored series (never by a method).

Two kinds of smoothness metric: **per-sample** ones (``velocity_fluctuation``,
``rms_joint_acceleration``, ``max_joint_step``) follow the paper's figures and depend on the
sampling (a method stepping per sample has speeds ∝ 1/dt, a velocity-level one jumps ∝ dt):
compare them only within one scene and sampling. **Period-independent** ones
(``velocity_variation``, ``joint_travel_per_m``) converge as the sampling is refined, so they can
be pooled across scenes. Revolute joints (rad) and prismatic joints (m) are never mixed in one
figure: the plain columns cover the revolute joints, the ``*_prismatic`` ones the prismatic joints
(absent where a robot has none).

Inputs per sample k = 0…N: time t_k (s), joint vector q_k, path point x_k and FK end point
p_k (m), d_min_k and clearance_k (m), H_k, the number of pairs in contact c_k, the step
time s_k (s; s_0 = 0, not a step) and, for ``pose`` tasks, the orientation error
``ε_k = ‖log3(R_d,kᵀ R_k)‖`` (rad) between the path's and the frame's orientation. The joint
velocity uses the method's own period ``dt = t_{k+1} − t_k``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from redbench.running.executability import executability_metrics, finite_differences

# per joint kind: (column stem, function of the series restricted to those joints)
SMOOTHNESS_STEMS = ("velocity_fluctuation", "rms_joint_acceleration", "max_joint_speed", "max_joint_step",
                    "velocity_variation", "joint_travel_per_m")
PER_SAMPLE = ("velocity_fluctuation", "rms_joint_acceleration", "max_joint_step")
PERIOD_INDEPENDENT = ("velocity_variation", "joint_travel_per_m")
METRIC_COLUMNS = (
    "steps", "max_tracking_error_m", "rms_tracking_error_m", "max_orientation_error_rad", "min_clearance_m",
    "min_clearance_after_q0_m", "initial_clearance_m", "min_dmin_m", "collisions",
    *SMOOTHNESS_STEMS, *(f"{stem}_prismatic" for stem in SMOOTHNESS_STEMS),
    "longest_stall_samples", "stalled", "on_path",
    "final_H", "max_H", "sum_H", "sum_H_after_q0",
    "speed_limit_ratio", "acceleration_limit_ratio", "jerk_limit_ratio", "executable_as_timed",
    "acceleration_limit_ratio_in_motion", "jerk_limit_ratio_in_motion", "executable_in_motion",
    "time_optimal_duration_s", "time_optimal_gridpoints", "duration_ratio",
    "timed_runs", "median_step_s", "p90_step_s", "total_s",
)
TIMING_COLUMNS = ("median_step_s", "p90_step_s", "total_s")
# Practical margins (SI units of the metric): in a paired comparison of two methods on the same instance, a
# difference smaller than the margin is a tie. 1 mm of clearance: the order of an arm's positioning
# repeatability (±0.1 mm for the Panda and the UR5) times ten, and of the safety distances a QP IK keeps
# (0.2 mm here); a matrix may set its own (`[margins] min_clearance_m = ...`).
PRACTICAL_MARGINS = {"min_clearance_m": 1e-3}
# the largest margin a matrix may declare (m): beyond it every difference a report prints would be a tie
MAX_PRACTICAL_MARGINS = {"min_clearance_m": 0.1}
# Runtime: a method timed within FLOOR_MARGIN of its lean floor (``redbench perf``) is timed as its algorithm, not
# its framework; a runtime ratio within RUNTIME_TIE of 1 is a tie (claim 6)
FLOOR_MARGIN = 1.3
RUNTIME_TIE = 0.05
# Comparable cells (``stalled``, ``on_path``): a cell that holds still while its target moves, or that leaves
# the path, is shown and marked but never ranked best. Stalled: every joint moved at most STALL_STEP (rad or m) over
# STALL_SPAN consecutive samples while the target moved more than STALL_STEP (m) in each. On the path: a max
# tracking error within ON_PATH_M (the gain sweep's rule, scripts/gain-sweep) and, for a pose task, a max
# orientation error within ON_PATH_RAD.
STALL_STEP = 1e-9
STALL_SPAN = 5
ON_PATH_M = 1e-2
ON_PATH_RAD = 5e-2
# timed_runs: how many runs the step times are the median of (0: the one untimed run's own times, a
# cell of a matrix that did not ask for timing); set by the harness, not computed from the series


@dataclass(frozen=True)
class Series:
    """The per-sample series of one cell (see the module docstring)."""

    t: np.ndarray
    q: np.ndarray
    target: np.ndarray
    end_point: np.ndarray
    d_min: np.ndarray
    clearance: np.ndarray
    h: np.ndarray
    contacts: np.ndarray
    step_s: np.ndarray
    orientation_error: np.ndarray | None = None  # rad, pose tasks only


def tracking_errors(s: Series) -> np.ndarray:
    """``e_k = ‖p_k − x_k‖`` (m): FK end point to the path at every sample."""
    return np.linalg.norm(s.end_point - s.target, axis=1)


def joint_velocities(s: Series) -> np.ndarray:
    """``q̇_k = (q_{k+1} − q_k) / (t_{k+1} − t_k)`` (rad/s or m/s), N × n."""
    return finite_differences(s.t, s.q, orders=1)["velocity"]


def velocity_fluctuation(s: Series) -> float:
    """``max_{k,j} |q̇_{k+1,j} − q̇_{k,j}|`` (rad/s): the largest jump of joint velocity."""
    qd = joint_velocities(s)
    return float(np.abs(np.diff(qd, axis=0)).max()) if len(qd) > 1 else 0.0


def rms_joint_acceleration(s: Series) -> float:
    """``sqrt(mean_{k,j} ((q̇_{k+1,j} − q̇_{k,j}) / dt_k)²)`` (rad/s²), dt_k = t_{k+1} − t_k."""
    acc = finite_differences(s.t, s.q, orders=2)["acceleration"]
    return float(np.sqrt(np.mean(acc**2))) if len(acc) else 0.0


def max_joint_step(s: Series) -> float:
    """``max_{k,j} |q_{k+1,j} − q_{k,j}|`` (rad, or m): the largest joint displacement per sample."""
    return float(np.abs(np.diff(s.q, axis=0)).max()) if len(s.q) > 1 else 0.0


def velocity_variation(s: Series) -> float:
    """``max_j Σ_k |q̇_{k+1,j} − q̇_{k,j}|`` (rad/s): the total variation of each joint's velocity,
    largest over joints; it converges to ``∫|q̈_j| dt`` as the sampling is refined (period-independent)."""
    qd = joint_velocities(s)
    return float(np.abs(np.diff(qd, axis=0)).sum(axis=0).max()) if len(qd) > 1 else 0.0


def path_length(s: Series) -> float:
    """``Σ_k ‖x_{k+1} − x_k‖`` (m): the length of the sampled path."""
    return float(np.linalg.norm(np.diff(s.target, axis=0), axis=1).sum())


MIN_PATH_LENGTH_M = 1e-9  # shorter paths (a zero-length one, rounding) have no per-metre figures


def joint_travel_per_m(s: Series) -> float | None:
    """``Σ_k Σ_j |q_{k+1,j} − q_{k,j}| / L`` (rad per m of path, or m per m): the joint motion spent per
    metre of task path; period-independent for a converged trajectory; undefined (None, not stored) for a
    path shorter than ``MIN_PATH_LENGTH_M``, where it would divide by rounding noise."""
    length = path_length(s)
    return float(np.abs(np.diff(s.q, axis=0)).sum() / length) if length >= MIN_PATH_LENGTH_M else None


def longest_stall(s: Series) -> int:
    """The longest run of consecutive sample intervals k → k+1 in which ``max_j |q_{k+1,j} − q_{k,j}| ≤
    STALL_STEP`` while ``‖x_{k+1} − x_k‖ > STALL_STEP``: the method held still while its target moved."""
    if len(s.q) < 2:
        return 0
    held = (np.abs(np.diff(s.q, axis=0)).max(axis=1) <= STALL_STEP) & (
        np.linalg.norm(np.diff(s.target, axis=0), axis=1) > STALL_STEP)
    longest = run = 0
    for still in held:
        run = run + 1 if still else 0
        longest = max(longest, run)
    return longest


def comparability(max_error: float, max_orientation_error: float | None, stall: int) -> dict[str, int]:
    """``stalled`` (1 if the longest stall reaches ``STALL_SPAN`` samples) and ``on_path`` (1 if the max
    tracking error is within ``ON_PATH_M`` and, where there is one, the max orientation error within
    ``ON_PATH_RAD``)."""
    on_path = max_error <= ON_PATH_M and (max_orientation_error is None or max_orientation_error <= ON_PATH_RAD)
    return {"longest_stall_samples": int(stall), "stalled": int(stall >= STALL_SPAN), "on_path": int(on_path)}


def _smoothness(s: Series) -> dict[str, float]:
    qd = joint_velocities(s)
    per_metre = joint_travel_per_m(s)
    return {
        "velocity_fluctuation": velocity_fluctuation(s),
        "rms_joint_acceleration": rms_joint_acceleration(s),
        "max_joint_speed": float(np.abs(qd).max()) if qd.size else 0.0,
        "max_joint_step": max_joint_step(s),
        "velocity_variation": velocity_variation(s),
        **({} if per_metre is None else {"joint_travel_per_m": per_metre}),
    }


def _joints(s: Series, mask: np.ndarray) -> Series:
    return replace(s, q=s.q[:, mask])


def compute_metrics(s: Series, prismatic: np.ndarray | None = None, limits=None,
                    duration: str = "refined") -> dict[str, float]:
    """Every metric of ``METRIC_COLUMNS`` from the series (units in the names). ``prismatic`` marks
    the prismatic joints (default none): the smoothness metrics are computed over the revolute joints
    (rad/s, rad/s², rad, rad/m) and, under ``*_prismatic``, over the prismatic ones (m/s, m/s², m,
    m/m); a robot without one kind has no columns for it, a position task no orientation error. With
    ``limits`` (the robot's joint limits, as the scene tightens them), the executability metrics of
    ``executability.py``: ratios to the limits at the scene's timing, executable as timed, and the TOPP-RA
    time-optimal duration of the same joint path (``duration``: "refined", "first grid" or "none", as
    ``executability_metrics`` takes it)."""
    e = tracking_errors(s)
    steps = s.step_s[1:]
    prismatic = np.zeros(s.q.shape[1], bool) if prismatic is None else np.asarray(prismatic, bool)
    metrics = {
        "steps": int(len(s.t) - 1),
        "max_tracking_error_m": float(e.max()),
        "rms_tracking_error_m": float(np.sqrt(np.mean(e**2))),
        **({} if s.orientation_error is None else {"max_orientation_error_rad": float(s.orientation_error.max())}),
        "min_clearance_m": float(s.clearance.min()),
        # after q0, which every method shares: the closest approach the method's own choices decide
        "min_clearance_after_q0_m": float(s.clearance[1:].min()) if len(s.clearance) > 1 else float(s.clearance[0]),
        "initial_clearance_m": float(s.clearance[0]),  # at q0, the same for every method of a scene
        "min_dmin_m": float(s.d_min.min()),
        "collisions": int(np.count_nonzero(s.contacts > 0)),
    }
    metrics.update(comparability(metrics["max_tracking_error_m"], metrics.get("max_orientation_error_rad"),
                                 longest_stall(s)))
    if (~prismatic).any():
        metrics.update(_smoothness(_joints(s, ~prismatic)))
    if prismatic.any():
        metrics.update({f"{k}_prismatic": v for k, v in _smoothness(_joints(s, prismatic)).items()})
    metrics.update(executability_metrics(s.t, s.q, limits, duration))  # none without limits (executability.py)
    metrics.update({
        "final_H": float(s.h[-1]),
        "max_H": float(s.h.max()),  # > 0 iff d_min came within λ: the criterion engaged at some sample
        "sum_H": float(s.h.sum()),  # Σ_k H_v over the samples: the least-criterion optimum's objective
        "sum_H_after_q0": float(s.h[1:].sum()),  # the same without H_v(q0), which every method shares
        "median_step_s": float(np.median(steps)) if len(steps) else 0.0,
        "p90_step_s": float(np.percentile(steps, 90)) if len(steps) else 0.0,
        "total_s": float(steps.sum()),
    })
    return metrics
