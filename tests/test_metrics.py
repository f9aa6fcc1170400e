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
    assert m["initial_clearance_m"] == 0.1 and m["min_clearance_m"] == -0.01
    assert m["rms_tracking_error_m"] == pytest.approx(np.sqrt((9e-6 + 16e-6) / 3))
    assert m["min_clearance_m"] == -0.01 and m["min_dmin_m"] == 0.2 and m["collisions"] == 1
    assert m["median_step_s"] == pytest.approx(2e-3) and m["total_s"] == pytest.approx(4e-3)
    assert m["p90_step_s"] == pytest.approx(1e-3 + 0.9 * 2e-3)


def test_the_largest_velocity_jump_is_found_wherever_it_is():
    # q̇ = 0, 5, 5.5, 6 rad/s: the largest jump (5) comes first
    s = series(q=np.cumsum([[0.0], [0.0], [0.5], [0.55], [0.6]], axis=0), t=[0.0, 0.1, 0.2, 0.3, 0.4])
    assert compute_metrics(s)["velocity_fluctuation"] == pytest.approx(5.0)


def sampled_quadratic(dt: float, a: float = 0.8, c: float = 0.3, v: float = 0.2, duration: float = 1.0):
    """q = (c t², a t²) (a prismatic then a revolute joint) along a straight path x = (v t, 0, 0),
    sampled every dt seconds: the same continuous trajectory at any dt."""
    t = np.linspace(0.0, duration, round(duration / dt) + 1)
    q = np.stack([c * t**2, a * t**2], axis=1)
    target = np.stack([v * t, 0 * t, 0 * t], axis=1)
    return series(q=q, t=t, target=target, end=target)


@pytest.mark.parametrize("dt", [0.01, 0.005])
def test_smoothness_metrics_by_hand_at_two_periods(dt):
    a, c, v, duration = 0.8, 0.3, 0.2, 1.0
    m = compute_metrics(sampled_quadratic(dt), prismatic=np.array([True, False]))
    # per-sample: q̇_{k+1} − q̇_k = 2 a dt exactly; the last step is a(T² − (T − dt)²)
    assert m["velocity_fluctuation"] == pytest.approx(2 * a * dt, rel=1e-9)
    assert m["max_joint_step"] == pytest.approx(a * (duration**2 - (duration - dt) ** 2), rel=1e-9)
    # period-independent: Σ|Δq̇| = 2a(T − dt) -> 2aT; travel per metre = aT² / (vT) exactly
    assert m["velocity_variation"] == pytest.approx(2 * a * (duration - dt), rel=1e-9)
    assert m["velocity_variation"] == pytest.approx(2 * a * duration, rel=dt / duration + 1e-9)
    assert m["joint_travel_per_m"] == pytest.approx(a * duration / v, rel=1e-9)
    # RMS acceleration of a quadratic is 2a at any period (for a smooth trajectory)
    assert m["rms_joint_acceleration"] == pytest.approx(2 * a, rel=1e-9)
    # the prismatic joint (m) is reported on its own, never mixed into the revolute maximum
    assert m["velocity_fluctuation_prismatic"] == pytest.approx(2 * c * dt, rel=1e-9)
    assert m["joint_travel_per_m_prismatic"] == pytest.approx(c * duration / v, rel=1e-9)
    assert m["max_joint_speed"] == pytest.approx(a * (2 * duration - dt), rel=1e-9)


def test_per_sample_metrics_scale_and_period_independent_ones_do_not():
    coarse = compute_metrics(sampled_quadratic(0.01))
    fine = compute_metrics(sampled_quadratic(0.001))
    assert fine["velocity_fluctuation"] == pytest.approx(coarse["velocity_fluctuation"] / 10, rel=1e-9)
    assert fine["max_joint_step"] == pytest.approx(coarse["max_joint_step"] / 10, rel=2e-2)
    assert fine["joint_travel_per_m"] == pytest.approx(coarse["joint_travel_per_m"], rel=1e-9)
    assert fine["velocity_variation"] == pytest.approx(coarse["velocity_variation"], rel=1e-2)


def test_a_robot_with_one_kind_of_joint_has_no_columns_for_the_other():
    m = compute_metrics(sampled_quadratic(0.01))  # all revolute
    assert "velocity_fluctuation" in m and not any(k.endswith("_prismatic") for k in m)
    m = compute_metrics(sampled_quadratic(0.01), prismatic=np.array([True, True]))
    assert "velocity_fluctuation" not in m and "velocity_fluctuation_prismatic" in m


def test_max_h_is_the_largest_criterion_value_not_the_last():
    from dataclasses import replace
    s = replace(series(q=np.zeros((4, 1)), t=[0, 1, 2, 3]), h=np.array([0.0, 2.5, 0.5, 0.0]))
    m = compute_metrics(s)
    assert (m["max_H"], m["final_H"]) == (2.5, 0.0)
    never = compute_metrics(replace(s, h=np.zeros(4)))
    assert never["max_H"] == 0.0  # the criterion never engaged


def test_explorer_units_by_hand():
    from redbench.reporting.explorer.payload import metric_unit
    assert metric_unit("joint_travel_per_m") == "rad/m" and metric_unit("joint_travel_per_m_prismatic") == "m/m"
    assert metric_unit("min_clearance_m") == "m" and metric_unit("median_step_s") == "s"
    assert metric_unit("max_H") == "" and metric_unit("collisions") == "samples"


def test_a_zero_length_path_has_no_per_metre_figures(tmp_path):
    """A path that stays at q0's task point (a line to its own start): the cell is ok, its joint travel per
    metre is undefined (no number stored; it read up to 6.2e12 rad/m from rounding), the rest measured."""
    from redbench.reporting.results_view import ResultsView
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix
    from tests.test_bad_input_cli import S1_TEXT

    s = series(q=[[0.0], [0.1], [0.3]], t=[0.0, 0.1, 0.2])  # targets all zero: length 0
    m = compute_metrics(s)
    assert "joint_travel_per_m" not in m and m["max_joint_step"] == pytest.approx(0.2)
    scene = tmp_path / "still.toml"
    scene.write_text(S1_TEXT.replace("to = [146.6, 10]", "to = [186.60254037844388, 50.0]"))
    matrix = tmp_path / "m.toml"
    matrix.write_text(f'name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["{scene}"]\nmethods = ["gpm", "qp"]\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    cells = ResultsView(tmp_path / "out").cells
    assert list(cells.status) == ["ok", "ok"]
    assert cells.joint_travel_per_m.isna().all() and cells.max_tracking_error_m.notna().all()


def test_a_stall_is_counted_by_hand_only_while_the_target_moves():
    """Joint motion per interval 0.1, 0, 0, 0, 0, 0, 0.1 with the target moving 1 cm per interval: the longest
    stall is 5 intervals, which reaches the declared span (5); the same joints with the target still are no
    stall. A 2 cm error is off the path (1 cm), 5 mm on it."""
    q = np.array([[0.0], [0.1], [0.1], [0.1], [0.1], [0.1], [0.1], [0.2]])
    t = np.arange(8) * 0.1
    moving = np.column_stack([np.arange(8) * 0.01, np.zeros(8), np.zeros(8)])
    m = compute_metrics(series(q=q, t=t, target=moving, end=moving + [0.0, 2e-2, 0.0]))
    assert (m["longest_stall_samples"], m["stalled"], m["on_path"]) == (5, 1, 0)
    still = np.zeros((8, 3))
    m = compute_metrics(series(q=q, t=t, target=still, end=still + [0.0, 5e-3, 0.0]))
    assert (m["longest_stall_samples"], m["stalled"], m["on_path"]) == (0, 0, 1)
    q[4] += 1e-3  # one interval of motion splits the stall into 2 and 2
    m = compute_metrics(series(q=q, t=t, target=moving, end=moving))
    assert (m["longest_stall_samples"], m["stalled"]) == (2, 0)


def test_a_pose_task_leaves_the_path_by_its_orientation_too():
    from dataclasses import replace

    t = np.arange(4) * 0.1
    s = series(q=[[0.0], [0.1], [0.2], [0.3]], t=t)
    assert compute_metrics(replace(s, orientation_error=np.array([0, 0.01, 0.04, 0.0])))["on_path"] == 1
    assert compute_metrics(replace(s, orientation_error=np.array([0, 0.01, 0.06, 0.0])))["on_path"] == 0
