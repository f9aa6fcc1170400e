"""Metrics of a run, computed by the harness from the stored series (never by a method).

Inputs per sample k = 0…N: time t_k (s), joint vector q_k, path point x_k and FK end point
p_k (m), d_min_k and clearance_k (m), H_k, the number of pairs in contact c_k, and the step
time s_k (s; s_0 = 0, not a step). The joint velocity uses the method's own period
``dt = t_{k+1} − t_k``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METRIC_COLUMNS = (
    "steps", "max_tracking_error_m", "rms_tracking_error_m", "min_clearance_m", "min_dmin_m", "collisions",
    "velocity_fluctuation", "rms_joint_acceleration", "max_joint_speed", "final_H", "median_step_s",
    "p90_step_s", "total_s",
)
TIMING_COLUMNS = ("median_step_s", "p90_step_s", "total_s")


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


def tracking_errors(s: Series) -> np.ndarray:
    """``e_k = ‖p_k − x_k‖`` (m): FK end point to the path at every sample."""
    return np.linalg.norm(s.end_point - s.target, axis=1)


def joint_velocities(s: Series) -> np.ndarray:
    """``q̇_k = (q_{k+1} − q_k) / (t_{k+1} − t_k)`` (rad/s or m/s), N × n."""
    return np.diff(s.q, axis=0) / np.diff(s.t)[:, None]


def velocity_fluctuation(s: Series) -> float:
    """``max_{k,j} |q̇_{k+1,j} − q̇_{k,j}|`` (rad/s): the largest jump of joint velocity."""
    qd = joint_velocities(s)
    return float(np.abs(np.diff(qd, axis=0)).max()) if len(qd) > 1 else 0.0


def rms_joint_acceleration(s: Series) -> float:
    """``sqrt(mean_{k,j} ((q̇_{k+1,j} − q̇_{k,j}) / dt_k)²)`` (rad/s²), dt_k = t_{k+1} − t_k."""
    qd = joint_velocities(s)
    if len(qd) < 2:
        return 0.0
    acc = np.diff(qd, axis=0) / np.diff(s.t)[1:, None]
    return float(np.sqrt(np.mean(acc**2)))


def compute_metrics(s: Series) -> dict[str, float]:
    """Every metric of ``METRIC_COLUMNS`` from the series (units in the names; speeds in
    rad/s, accelerations in rad/s², for prismatic joints m/s and m/s²)."""
    e = tracking_errors(s)
    steps = s.step_s[1:]
    qd = joint_velocities(s)
    return {
        "steps": int(len(s.t) - 1),
        "max_tracking_error_m": float(e.max()),
        "rms_tracking_error_m": float(np.sqrt(np.mean(e**2))),
        "min_clearance_m": float(s.clearance.min()),
        "min_dmin_m": float(s.d_min.min()),
        "collisions": int(np.count_nonzero(s.contacts > 0)),
        "velocity_fluctuation": velocity_fluctuation(s),
        "rms_joint_acceleration": rms_joint_acceleration(s),
        "max_joint_speed": float(np.abs(qd).max()) if len(qd) else 0.0,
        "final_H": float(s.h[-1]),
        "median_step_s": float(np.median(steps)) if len(steps) else 0.0,
        "p90_step_s": float(np.percentile(steps, 90)) if len(steps) else 0.0,
        "total_s": float(steps.sum()),
    }
