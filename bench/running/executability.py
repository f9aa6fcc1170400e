"""Whether a trajectory could be executed by the real robot as timed, and how long it would take at the
fastest: from the stored configuration series and the robot's joint limits (``redbench.robots.limits``).

**At the scene's own timing**, with the harness's differencing (t_k the sample times, dt_k = t_{k+1} − t_k):
``q̇_k = (q_{k+1} − q_k)/dt_k``, ``q̈_k = (q̇_{k+1} − q̇_k)/dt_{k+1}``, ``q⃛_k = (q̈_{k+1} − q̈_k)/dt_{k+2}``; the
ratio of each to its limit is ``max_{k,j} |x_{k,j}| / limit_j``, present only where the robot (or scene) gives
that limit. Two readings, labelled:

- **rest to rest** (``speed_limit_ratio``, ``acceleration_limit_ratio``, ``jerk_limit_ratio``,
  ``executable_as_timed``): the arm is at rest before the first sample and after the last, as TOPP-RA's
  boundary conditions have it (zero path velocity at both ends; the acceleration at the ends is free). The
  series is padded with one sample held at q_0 at t_0 − dt_0 and one held at q_{N−1} at t_{N−1} + dt_{N−2}
  (``at_rest_ends``), so the start from rest (q̈ = q̇_0/dt_0) and the stop (q̈ = −q̇_{N−2}/dt_{N−2}) are charged:
  a trajectory whose first sample already moves at full speed is not executable as timed. The speed ratio is
  the same in both readings (the padding adds only zero velocities).
- **in motion** (``acceleration_limit_ratio_in_motion``, ``jerk_limit_ratio_in_motion``,
  ``executable_in_motion``): between the stored samples only, the ends not charged (the reading before the
  rest-to-rest one existed).

``executable_*`` is 1 when every available ratio of its reading is ≤ 1, judged only where velocity and
acceleration limits are both given (else not available).

**Time-optimal duration** (``time_optimal_duration_s``): the least time to follow the same joint path, rest
to rest, within the velocity and acceleration limits, by TOPP-RA (``toppra``): the path is the cubic spline
through the stored configurations with the sample times as its parameter (``toppra.SplineInterpolator``,
not-a-knot ends; a zig-zag between samples is followed as the spline draws it: the path between the samples
is this interpolation's, stated, not the method's), discretised on a uniform grid of the path parameter. The
grid is refined (``TOPP_GRIDPOINTS``, doubled up to ``TOPP_MAX_GRIDPOINTS``) until the last doubling moved the
duration by less than half a unit of its ``TOPP_DIGITS``-th significant digit, the digits the reports print
(``refined_time_optimal_duration``); the grid used is stored (``time_optimal_gridpoints``; at the cap the last
digit may still move). A family instance's duration is on the first grid only (its reports print rates, not
durations; the refinement costs up to 30 times as much per cell), its grid stored as such. ``duration_ratio``
is the duration over the scene's (above 1: the path must be slowed to be executed). Jerk is not in it:
TOPP-RA bounds velocity and acceleration along a path, and a jerk-limited point-to-point generator (ruckig)
would not follow the path.
"""

from __future__ import annotations

import numpy as np

TOPP_GRIDPOINTS = 1000
TOPP_MAX_GRIDPOINTS = 16000
TOPP_DIGITS = 3


KINDS = ("velocity", "acceleration", "jerk")


def finite_differences(t: np.ndarray, q: np.ndarray, orders: int = 3) -> dict[str, np.ndarray]:
    """The harness's differencing (module docstring): the joint velocity, acceleration and jerk series
    (N, N−1, N−2 rows), the first ``orders`` of them. ``metrics.py`` takes its velocities and accelerations
    from here too."""
    dt = np.diff(t)
    out, current = {}, q
    for order, kind in enumerate(KINDS[:orders]):
        current = np.diff(current, axis=0) / dt[order:, None] if len(current) > 1 else np.zeros((0, q.shape[1]))
        out[kind] = current
    return out


def at_rest_ends(t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The series with the arm at rest before and after it: one sample held at q_0 at t_0 − dt_0 and one held at
    q_{N−1} at t_{N−1} + dt_{N−2} (module docstring); a series of fewer than two samples as it is."""
    if len(t) < 2:
        return t, q
    times = np.concatenate([[t[0] - (t[1] - t[0])], t, [t[-1] + (t[-1] - t[-2])]])
    return times, np.concatenate([q[:1], q, q[-1:]])


def limit_ratios(t: np.ndarray, q: np.ndarray, limits, from_rest: bool = False) -> dict[str, float]:
    """``{kind: max_{k,j} |d^n q / dt^n| / limit_j}`` for each kind the limits give; with ``from_rest``, of the
    series at rest before and after it (``at_rest_ends``)."""
    if from_rest:
        t, q = at_rest_ends(t, q)
    out = {}
    for kind, values in finite_differences(t, q).items():
        limit = limits.of(kind)
        if limit is not None:
            out[kind] = float(np.max(np.abs(values) / limit)) if len(values) else 0.0
    return out


def refined_time_optimal_duration(t: np.ndarray, q: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                                  start: int = TOPP_GRIDPOINTS, cap: int = TOPP_MAX_GRIDPOINTS,
                                  digits: int = TOPP_DIGITS) -> tuple[float | None, int]:
    """``time_optimal_duration`` on grids of ``start``, 2 ``start``, … points until the change from one grid to
    the next is below half a unit of the ``digits``-th significant digit, or ``cap`` is reached: (the finer grid's
    duration, its points); (None, points) where TOPP-RA finds no parametrisation on a grid. TOPP-RA's duration
    converges about linearly in the grid spacing (each doubling halves the change), so the change from the last
    doubling is also about the error left."""
    points = start
    previous = time_optimal_duration(t, q, velocity, acceleration, points)
    while previous is not None and previous > 0 and points < cap:
        points = min(2 * points, cap)
        current = time_optimal_duration(t, q, velocity, acceleration, points)
        if current is None or abs(current - previous) < half_unit(current, digits):
            return current, points
        previous = current
    return previous, points


def half_unit(value: float, digits: int) -> float:
    """Half a unit of the ``digits``-th significant digit of ``value`` (> 0)."""
    return 0.5 * 10.0 ** (np.floor(np.log10(abs(value))) - digits + 1)


def time_optimal_duration(t: np.ndarray, q: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                          gridpoints: int = TOPP_GRIDPOINTS) -> float | None:
    """The TOPP-RA minimum time (s) of the spline through ``q`` at parameters ``t``, rest to rest, within
    ``|q̇_j| ≤ velocity_j`` and ``|q̈_j| ≤ acceleration_j``, on a grid of ``gridpoints``; None if TOPP-RA finds no
    parametrisation."""
    import toppra

    if len(t) < 2 or np.allclose(q, q[0]):
        return 0.0
    path = toppra.SplineInterpolator(np.asarray(t, float), np.asarray(q, float))
    constraints = [toppra.constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])),
                   toppra.constraint.JointAccelerationConstraint(np.column_stack([-acceleration, acceleration]))]
    solver = toppra.algorithm.TOPPRA(constraints, path, gridpoints=np.linspace(t[0], t[-1], gridpoints),
                                     parametrizer="ParametrizeConstAccel")
    trajectory = solver.compute_trajectory(0.0, 0.0)
    return None if trajectory is None else float(trajectory.duration)


DURATIONS = ("refined", "first grid", "none")


def executability_metrics(t: np.ndarray, q: np.ndarray, limits, duration: str = "refined") -> dict[str, float]:
    """The metrics of the module docstring that the limits allow (an empty dict for a robot without any).
    ``duration``: the time-optimal duration on the refined grid ("refined"), on the first grid of
    ``TOPP_GRIDPOINTS`` only ("first grid": a family instance's, whose reports print rates, not durations, and
    whose refinement would cost up to 30 times as much per cell), or not at all ("none": the perturbation probe's,
    which compares outcomes only)."""
    if duration not in DURATIONS:
        raise ValueError(f"duration {duration!r}; valid: {', '.join(DURATIONS)}")
    if limits is None:
        return {}
    ratios = limit_ratios(t, q, limits, from_rest=True)
    in_motion = limit_ratios(t, q, limits)
    out = {f"{'speed' if kind == 'velocity' else kind}_limit_ratio": value for kind, value in ratios.items()}
    out.update({f"{kind}_limit_ratio_in_motion": value for kind, value in in_motion.items() if kind != "velocity"})
    if limits.velocity is not None and limits.acceleration is not None:
        out["executable_as_timed"] = float(all(value <= 1.0 for value in ratios.values()))
        out["executable_in_motion"] = float(all(value <= 1.0 for value in in_motion.values()))
        seconds = None
        if duration != "none":  # the first grid is the refinement capped at its start
            cap = TOPP_MAX_GRIDPOINTS if duration == "refined" else TOPP_GRIDPOINTS
            seconds, points = refined_time_optimal_duration(t, q, limits.velocity, limits.acceleration, cap=cap)
        if seconds is not None:
            out["time_optimal_duration_s"] = seconds
            out["time_optimal_gridpoints"] = float(points)
            out["duration_ratio"] = seconds / float(t[-1] - t[0])
    return out
