"""Executability: the limit ratios at a cell's timing and the TOPP-RA time-optimal duration, against closed
forms; the robots' published limits against their URDFs; bad limit files and scene limits refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from redbench.errors import RobotFileError, SceneFileError
from redbench.problem.catalog import load_problem
from redbench.robots import load_robot
from redbench.robots.limits import JointLimits, read_limits
from redbench.running.executability import executability_metrics, limit_ratios, time_optimal_duration
from tests.test_bad_input_cli import S1_TEXT


def rest_to_rest(d: float, v: float, a: float) -> float:
    """The minimum time of a rest-to-rest move of d with |q̇| ≤ v, |q̈| ≤ a: 2√(d/a) while the peak speed
    √(a d) stays below v, else d/v + v/a (accelerate, cruise, brake)."""
    return 2 * math.sqrt(d / a) if math.sqrt(a * d) <= v else d / v + v / a


@pytest.mark.parametrize("d, v, a", [(1.0, 2.0, 1.0), (0.3, 2.0, 5.0), (2.0, 0.5, 4.0), (1.5, 1.0, 1.0)])
def test_time_optimal_duration_of_a_single_joint_move_matches_the_closed_form(d, v, a):
    t = np.linspace(0.0, 1.0, 60)
    q = (d * t)[:, None]  # a straight joint path; its timing is what TOPP-RA chooses
    got = time_optimal_duration(t, q, np.array([v]), np.array([a]))
    assert got == pytest.approx(rest_to_rest(d, v, a), rel=0.01)


def test_limit_ratios_by_hand():
    """q = c t² on one joint at dt = 0.1: q̇ = c (2k + 1) dt, q̈ = 2c, q⃛ = 0, so with c = 3 over 1 s the speed is
    at most 3 · 19 · 0.1 = 5.7 and the acceleration 6: against limits 2.85, 2 and 1 the ratios are 2, 3, 0."""
    t = np.linspace(0.0, 1.0, 11)
    q = (3.0 * t**2)[:, None]
    limits = JointLimits("one", velocity=np.array([2.85]), acceleration=np.array([2.0]), jerk=np.array([1.0]))
    ratios = limit_ratios(t, q, limits)
    assert ratios["velocity"] == pytest.approx(2.0) and ratios["acceleration"] == pytest.approx(3.0)
    assert ratios["jerk"] == pytest.approx(0.0, abs=1e-9)
    # from rest to rest: velocities 0, 0.3, 0.9, …, 5.7, 0; accelerations 3, 6, …, 6, then the stop −5.7/0.1 = −57;
    # jerks (6 − 3)/0.1 = 30, 0, …, then (−57 − 6)/0.1 = −630: against 2 and 1, 28.5 and 630
    from_rest = limit_ratios(t, q, limits, from_rest=True)
    assert from_rest["velocity"] == pytest.approx(2.0) and from_rest["acceleration"] == pytest.approx(28.5)
    assert from_rest["jerk"] == pytest.approx(630.0)
    metrics = executability_metrics(t, q, limits)
    assert metrics["executable_as_timed"] == 0.0 and metrics["speed_limit_ratio"] == pytest.approx(2.0)
    assert metrics["acceleration_limit_ratio"] == pytest.approx(28.5)
    assert metrics["acceleration_limit_ratio_in_motion"] == pytest.approx(3.0)
    assert metrics["jerk_limit_ratio_in_motion"] == pytest.approx(0.0, abs=1e-9)
    # a tenth of it is within every limit between the samples, but its stop (0.57 rad/s in 0.1 s: 5.7 rad/s²,
    # 2.85 × the limit) is not: executable in motion, not rest to rest
    slow = executability_metrics(t, q * 0.1, limits)
    assert slow["executable_in_motion"] == 1.0 and slow["acceleration_limit_ratio_in_motion"] == pytest.approx(0.3)
    assert slow["executable_as_timed"] == 0.0 and slow["acceleration_limit_ratio"] == pytest.approx(2.85)
    # without acceleration limits: the ratio that can be computed, no verdict, no time-optimal duration
    speed_only = executability_metrics(t, q, JointLimits("one", velocity=np.array([2.85])))
    assert set(speed_only) == {"speed_limit_ratio"}
    assert executability_metrics(t, q, None) == {}


def test_published_limits_are_robot_data_beside_the_urdf():
    panda = load_robot("panda")
    assert panda.limits.sources["velocity"].startswith("Franka")
    np.testing.assert_allclose(panda.limits.velocity, panda.v_max, rtol=1e-12)  # the URDF carries Franka's speeds
    np.testing.assert_allclose(panda.limits.lower, panda.q_lower, atol=1e-4)
    np.testing.assert_allclose(panda.limits.upper, panda.q_upper, atol=1e-4)
    np.testing.assert_allclose(panda.limits.acceleration, [15, 7.5, 10, 12.5, 15, 20, 20])
    ur5 = load_robot("ur5-rail")
    assert ur5.limits.jerk is None and "ASSUMED" in ur5.limits.sources["acceleration"]
    planar = load_robot("planar3r")
    assert planar.limits.acceleration is None and "the paper gives no joint limits" in planar.limits.source


@pytest.mark.parametrize("text, key, fragment", [
    ('[velocity]\nmax = [1.0, 0.0, 1.0]\nsource = "x"\n', "velocity.max[1]", "must be a number in [0.001, 1000]"),
    ('[velocity]\nmax = [1.0, -2.0, 1.0]\nsource = "x"\n', "velocity.max[1]", "must be a number in [0.001, 1000]"),
    ('[velocity]\nmax = [1.0, nan, 1.0]\nsource = "x"\n', "velocity.max[1]", "must be a number in [0.001, 1000]"),
    ('[velocity]\nmax = [1.0, 1.0]\nsource = "x"\n', "velocity.max", "expected a list of 3 numbers"),
    ('[velocity]\nsource = "x"\n', "velocity.max", "missing"),
    ('[velocity]\nmax = [1.0, 1.0, 1.0]\n', "velocity.source", "say where the limit comes from"),
    ('[speed]\nmax = [1.0, 1.0, 1.0]\n', "speed", "unknown key"),
])
def test_a_bad_limits_file_names_the_file_and_key(tmp_path, text, key, fragment):
    path = tmp_path / "planar3r.toml"
    path.write_text('robot = "planar3r"\n' + text)
    with pytest.raises(RobotFileError) as err:
        read_limits(path, 3, "planar3r")
    assert err.value.key == key and fragment in str(err.value) and str(path) in str(err.value)


def _scene(tmp_path, limits: str):
    path = tmp_path / "s1.toml"
    path.write_text(S1_TEXT.replace("[criterion]", f"[limits]\n{limits}\n\n[criterion]"))
    return path


def test_a_scene_may_tighten_the_limits_but_not_loosen_them(tmp_path):
    problem = load_problem(_scene(tmp_path, "velocity = [1.0, 20.0, 1.0]".replace("20.0", "5.0")))
    np.testing.assert_allclose(problem.limits.velocity, [1.0, 5.0, 1.0])
    problem = load_problem(_scene(tmp_path, "acceleration = [4.0, 4.0, 4.0]"))  # a kind the robot lacks
    np.testing.assert_allclose(problem.limits.acceleration, [4.0, 4.0, 4.0])
    for limits, fragment in (("velocity = [1.0, 20.0, 1.0]", "may only tighten"),
                             ("velocity = [1.0, 1.0]", "has 3 joints, 2 limits given"),
                             ("velocity = [1.0, 0.0, 1.0]", "must be a number in [0.001, 1000]"),
                             ("speed = [1.0, 1.0, 1.0]", "unknown key")):
        with pytest.raises(SceneFileError) as err:
            load_problem(_scene(tmp_path, limits))
        assert fragment in str(err.value) and "limits" in err.value.key


def test_limit_ratios_take_the_size_of_negative_motion_and_acceleration_alone_makes_it_not_executable():
    """Joint 0 moves in the negative direction, q = −0.5 t² at dt = 0.1 over 1 s: |q̇| ≤ 0.5 · 19 · 0.1 = 0.95 and
    |q̈| = 1 (by hand); joint 1 stays. Against velocity limits 1 and acceleration limits 0.5 the speed is within
    its limit (0.95) and the acceleration beyond it (2.0): not executable as timed, by acceleration alone."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.column_stack([-0.5 * t**2, np.zeros_like(t)])
    limits = JointLimits("two", velocity=np.array([1.0, 1.0]), acceleration=np.array([0.5, 0.5]))
    ratios = limit_ratios(t, q, limits)
    assert ratios["velocity"] == pytest.approx(0.95) and ratios["acceleration"] == pytest.approx(2.0)
    metrics = executability_metrics(t, q, limits)
    assert metrics["speed_limit_ratio"] == pytest.approx(0.95) and metrics["executable_as_timed"] == 0.0
    # the same motion mirrored: the same ratios
    assert limit_ratios(t, -q, limits) == pytest.approx(ratios)


def test_duration_ratio_is_the_time_optimal_duration_over_the_scenes_own():
    """A straight 1.5 rad move of one joint over a 2 s scene with v = 1, a = 1: the rest-to-rest minimum is
    d/v + v/a = 2.5 s (by hand), so duration_ratio = 2.5 / 2 = 1.25 (> 1: it must be slowed)."""
    t = np.linspace(0.0, 2.0, 81)
    q = (0.75 * t)[:, None]
    metrics = executability_metrics(t, q, JointLimits("one", velocity=np.array([1.0]), acceleration=np.array([1.0])))
    assert metrics["time_optimal_duration_s"] == pytest.approx(2.5, rel=0.01)
    assert metrics["duration_ratio"] == pytest.approx(1.25, rel=0.01)


def test_finite_differences_on_uneven_samples_by_hand():
    """t = 0, 0.1, 0.3, 0.6 and q = 0, 1, 2, 4: q̇ = 1/0.1, 1/0.2, 2/0.3 = 10, 5, 6.667; q̈ = (5 − 10)/0.2,
    (6.667 − 5)/0.3 = −25, 5.556; q⃛ = (5.556 + 25)/0.3 = 101.85 (each difference over the later interval)."""
    from redbench.running.executability import finite_differences

    t = np.array([0.0, 0.1, 0.3, 0.6])
    q = np.array([0.0, 1.0, 2.0, 4.0])[:, None]
    d = finite_differences(t, q)
    np.testing.assert_allclose(d["velocity"][:, 0], [10.0, 5.0, 20.0 / 3.0])
    np.testing.assert_allclose(d["acceleration"][:, 0], [-25.0, (20.0 / 3.0 - 5.0) / 0.3])
    np.testing.assert_allclose(d["jerk"][:, 0], [((20.0 / 3.0 - 5.0) / 0.3 + 25.0) / 0.3])


def test_a_trajectory_that_starts_at_speed_is_charged_for_its_start():
    """q = t on one joint from the first sample, dt = 0.1 s over 1 s: 1 rad/s between every pair of samples and no
    acceleration between them, so in motion it is within v = 2, a = 5; from rest it must reach 1 rad/s in one period
    (1 / 0.1 = 10 rad/s², 2 × the limit) and stop the same way: not executable as timed. TOPP-RA, rest to rest, needs
    d/v + v/a = 0.5 + 0.4 = 0.9 s for the 1 rad (closed form), below the scene's 1 s."""
    t = np.linspace(0.0, 1.0, 11)
    q = t[:, None].copy()
    limits = JointLimits("one", velocity=np.array([2.0]), acceleration=np.array([5.0]))
    metrics = executability_metrics(t, q, limits)
    assert metrics["executable_in_motion"] == 1.0 and metrics["acceleration_limit_ratio_in_motion"] == 0.0
    assert metrics["executable_as_timed"] == 0.0 and metrics["acceleration_limit_ratio"] == pytest.approx(2.0)
    assert metrics["time_optimal_duration_s"] == pytest.approx(rest_to_rest(1.0, 2.0, 5.0), rel=1e-4)


def test_the_durations_grid_is_refined_until_its_printed_digits_hold():
    """A zig-zag joint path (the shape of a stepwise trajectory's small corrections): on 1000 points TOPP-RA's
    duration is 1.2 % high (2.575 s against 2.532 s on 16000 points); the refined one is the duration on the grid
    it returns, the last doubling moved it by less than half a unit of its third digit (0.005 s), and it is
    within that of the 16000-point duration. A straight move needs no refinement beyond the first doubling (it
    agrees with the closed form to 1e-5)."""
    from redbench.running.executability import refined_time_optimal_duration

    t = np.linspace(0.0, 2.0, 151)
    q = np.column_stack([0.8 * t + 0.003 * np.sin(2 * np.pi * 15 * t), 0.3 * np.cos(3 * t)])
    velocity, acceleration = np.array([1.5, 1.5]), np.array([8.0, 8.0])
    duration, points = refined_time_optimal_duration(t, q, velocity, acceleration)
    coarse = time_optimal_duration(t, q, velocity, acceleration, 1000)
    finest = time_optimal_duration(t, q, velocity, acceleration, 16000)
    assert points > 2000 and coarse - finest > 0.01 * finest
    assert duration == time_optimal_duration(t, q, velocity, acceleration, points)
    assert abs(time_optimal_duration(t, q, velocity, acceleration, points // 2) - duration) < 0.005
    assert abs(duration - finest) < 0.005
    straight, straight_points = refined_time_optimal_duration(t, (0.75 * t)[:, None], np.array([1.0]), np.array([1.0]))
    assert straight_points == 2000 and straight == pytest.approx(2.5, rel=1e-5)


def test_a_family_instance_keeps_the_first_grid_and_the_probe_computes_no_duration():
    """The three duration readings of one zig-zag path: refined (more than 1000 points), the first grid (a family
    instance's: 1000 points, TOPP-RA's own figure there) and none (the perturbation probe's); the ratios are the
    same in all three; an unknown reading is refused."""
    t = np.linspace(0.0, 2.0, 151)
    q = np.column_stack([0.8 * t + 0.003 * np.sin(2 * np.pi * 15 * t), 0.3 * np.cos(3 * t)])
    limits = JointLimits("two", velocity=np.array([1.5, 1.5]), acceleration=np.array([8.0, 8.0]))
    refined = executability_metrics(t, q, limits)
    first = executability_metrics(t, q, limits, "first grid")
    none = executability_metrics(t, q, limits, "none")
    assert refined["time_optimal_gridpoints"] > 1000 and first["time_optimal_gridpoints"] == 1000
    assert first["time_optimal_duration_s"] == time_optimal_duration(t, q, limits.velocity, limits.acceleration, 1000)
    assert "time_optimal_duration_s" not in none and "duration_ratio" not in none
    ratios = {k: v for k, v in refined.items() if "duration" not in k and "gridpoints" not in k}
    assert {k: first[k] for k in ratios} == ratios == {k: none[k] for k in ratios}
    with pytest.raises(ValueError, match="valid: refined, first grid, none"):
        executability_metrics(t, q, limits, "coarse")
