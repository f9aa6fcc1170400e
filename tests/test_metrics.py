import numpy as np
import pytest

from redbench.running.metrics import Series, compute_metrics


def series(q, t, target=None, end=None, dmin=None, clear=None, contacts=None, step_s=None):
    n = len(t)
    zeros = np.zeros((n, 3))
    return Series(t=np.asarray(t, float), q=np.asarray(q, float), target=zeros if target is None else target,
                  end_point=zeros if end is None else end, d_min=np.ones(n) if dmin is None else np.asarray(dmin),
                  clearance=np.ones(n) if clear is None else np.asarray(clear), h=np.arange(n, dtype=float),
                  contacts=np.zeros(n) if contacts is None else np.asarray(contacts),
                  step_s=np.zeros(n) if step_s is None else np.asarray(step_s, float))


def test_joint_velocity_metrics_by_hand():
    # one joint: q = 0, 0.1, 0.3, 0.3 at dt = 0.1 s -> q̇ = 1, 2, 0 rad/s
    s = series(q=[[0.0], [0.1], [0.3], [0.3]], t=[0.0, 0.1, 0.2, 0.3])
    m = compute_metrics(s)
    assert m["max_joint_speed"] == pytest.approx(2.0)
    assert m["velocity_fluctuation"] == pytest.approx(2.0)  # |0 − 2|
    # accelerations (2 − 1)/0.1 = 10, (0 − 2)/0.1 = −20 -> rms sqrt((100 + 400)/2)
    assert m["rms_joint_acceleration"] == pytest.approx(np.sqrt(250.0))
    assert m["steps"] == 3 and m["final_H"] == 3.0


def test_tracking_clearance_and_timing_by_hand():
    target = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    end = target + np.array([[0, 0, 0], [0, 3e-3, 0], [0, 0, 4e-3]])
    s = series(q=np.zeros((3, 2)), t=[0, 1, 2], target=target, end=end, dmin=[0.5, 0.2, 0.3],
               clear=[0.1, -0.01, 0.05], contacts=[0, 2, 0], step_s=[0.0, 1e-3, 3e-3])
    m = compute_metrics(s)
    assert m["max_tracking_error_m"] == pytest.approx(4e-3)
    assert m["rms_tracking_error_m"] == pytest.approx(np.sqrt((9e-6 + 16e-6) / 3))
    assert m["min_clearance_m"] == -0.01 and m["min_dmin_m"] == 0.2 and m["collisions"] == 1
    assert m["median_step_s"] == pytest.approx(2e-3) and m["total_s"] == pytest.approx(4e-3)
    assert m["p90_step_s"] == pytest.approx(1e-3 + 0.9 * 2e-3)
