import math

import numpy as np
import pytest

from redbench.robots import load_robot
from tests.handcalc import fk_3r_joints, fk_window_joints

S1_Q0 = np.array([math.pi / 6, math.pi / 6, math.pi / 2])
S2_Q0 = np.array([math.pi / 4, math.pi / 12, math.pi / 2])


@pytest.mark.parametrize("q0, expected_mm", [(S1_Q0, (186.60, 50.00)), (S2_Q0, (207.31, 34.11))])
def test_paper_q0_end_points(q0, expected_mm):
    robot = load_robot("planar3r")
    w = robot.task_point(q0)[:2]
    np.testing.assert_allclose(w * 1000, expected_mm, atol=0.005)
    np.testing.assert_allclose(w, fk_3r_joints(q0)[-1], atol=1e-15)


def test_planar3r_fk_matches_hand_fk_at_random_configurations():
    robot = load_robot("planar3r")
    rng = np.random.default_rng(0)
    for q in rng.uniform(-math.pi, math.pi, size=(50, 3)):
        np.testing.assert_allclose(robot.draw_points(q)[:, :2], fk_3r_joints(q), atol=1e-15)


def test_planar3r_jacobian_matches_finite_differences():
    robot = load_robot("planar3r")
    q = np.array([0.3, -0.7, 1.1])
    J = robot.task_jacobian(q, "xy")
    h = 1e-7
    fd = np.column_stack([(fk_3r_joints(q + h * e)[-1] - fk_3r_joints(q - h * e)[-1]) / (2 * h) for e in np.eye(3)])
    np.testing.assert_allclose(J, fd, atol=1e-8)


@pytest.mark.parametrize("branch", [1, -1])
def test_planar3r_manifold_reproduces_end_point_over_its_whole_range(branch):
    robot = load_robot("planar3r")
    manifold = robot.manifold("xy")
    rng = np.random.default_rng(branch + 5)
    targets = [fk_3r_joints(S1_Q0)[-1], fk_3r_joints(S2_Q0)[-1]] + [
        fk_3r_joints(q)[-1] for q in rng.uniform(-math.pi, math.pi, size=(20, 3))]
    for w in targets:
        interval = manifold.feasible_interval(w)
        assert interval is not None
        for theta1 in np.linspace(interval.low, interval.high, 301):
            point = manifold.configuration(w, np.array([theta1]), branch)
            assert point.feasible and point.q is not None
            assert np.all(np.isfinite(point.q))
            assert abs(point.q[0] - theta1) < 1e-15
            err_mm = np.linalg.norm(fk_3r_joints(point.q)[-1] - w) * 1000
            assert err_mm < 1e-9, (w, theta1, err_mm)
            assert manifold.branch_of(point.q) == branch or abs(point.q[2]) < 1e-6
        # outside the interval: infeasible, never NaN
        for theta1 in (interval.low - 1e-3, interval.high + 1e-3):
            if interval.high - interval.low < 2 * math.pi - 1e-2:
                point = manifold.configuration(w, np.array([theta1]), branch)
                assert not point.feasible and point.q is None


def test_planar3r_manifold_recovers_paper_q0():
    manifold = load_robot("planar3r").manifold("xy")
    for q0 in (S1_Q0, S2_Q0):
        point = manifold.configuration(fk_3r_joints(q0)[-1], q0[:1], 1)
        np.testing.assert_allclose(point.q, q0, atol=1e-12)


def test_unreachable_target_has_no_interval():
    manifold = load_robot("planar3r").manifold("xy")
    assert manifold.feasible_interval(np.array([0.31, 0.0])) is None
    assert manifold.configuration(np.array([0.31, 0.0]), np.array([0.0]), 1) == (None, False)


def test_window_fk_matches_hand_fk():
    robot = load_robot("window-manipulator")
    rng = np.random.default_rng(1)
    for q in np.column_stack([rng.uniform(-1, 0.6, 40), rng.uniform(-math.pi, math.pi, (40, 2))]):
        pts = robot.draw_points(q)[:, :2]
        np.testing.assert_allclose(pts, fk_window_joints(q), atol=1e-14)


@pytest.mark.parametrize("branch", [1, -1])
def test_window_manifold_reproduces_end_point(branch):
    robot = load_robot("window-manipulator")
    manifold = robot.manifold("xy")
    for w in ([0.0, 1.2], [0.3, 0.9], [0.3, 0.6], [0.15, 1.0]):
        w = np.array(w)
        interval = manifold.feasible_interval(w)
        assert interval is not None
        for d2 in np.linspace(interval.low, interval.high, 201):
            point = manifold.configuration(w, np.array([d2]), branch)
            assert point.feasible
            assert np.linalg.norm(fk_window_joints(point.q)[-1] - w) * 1000 < 1e-9
        point = manifold.configuration(w, np.array([interval.low - 1e-3]), branch)
        if interval.low > -1.0:  # bounded by reach, not by the joint limit
            assert point == (None, False)


def test_window_paper_q0_and_locked_platform_cannot_reach_end():
    robot = load_robot("window-manipulator")
    manifold = robot.manifold("xy")
    q0 = np.array([0.0, math.pi / 4, math.pi / 4])
    w0 = fk_window_joints(q0)[-1]
    np.testing.assert_allclose(w0 * 1000, [0.0, 1200.0], atol=0.05)
    np.testing.assert_allclose(manifold.configuration(w0, [0.0], 1).q, q0, atol=1e-12)
    w_end = np.array([0.3, 0.6])
    assert manifold.configuration(w_end, np.array([0.0]), 1) == (None, False)
    assert not manifold.feasible_interval(w_end).contains(0.0)


def test_panda_is_seven_dof_with_capsules_and_tcp():
    robot = load_robot("panda")
    assert robot.nq == 7
    assert robot.task_frame == "panda_hand_tcp"
    assert sum(type(g.geometry).__name__ == "Capsule" for g in robot.collision_model.geometryObjects) == 13
    assert robot.self_motion_indices("xyz") == (2, 4, 5, 6)
    assert robot.manifold("xyz") is None


def test_a_joint_dipping_past_its_limit_between_two_scan_points_splits_the_piece():
    """q(θ) = (θ − 0.5005)² − 0.00025² above its lower limit 0 except on (0.50025, 0.50075): a gap of 0.5 mm,
    narrower than the 1 mm scan stride and between two scan points (0.500 and 0.501, both feasible). The
    stride's cubic Hermite interpolant (central-difference slopes: exact on a quadratic) dips below the limit,
    so the stride is scanned again: two pieces, their ends at the gap's by hand to the bisection's tolerance."""
    from redbench.robots.base import SEARCH_TOL, scanned_pieces

    def joint(theta):
        return (np.asarray(theta, float) - 0.5005) ** 2 - 0.00025**2

    def many(thetas, branch):
        q = joint(thetas)[:, None]
        return np.where(q >= 0.0, q, np.nan)

    pieces = scanned_pieces(many, lambda x, b: joint(x) >= 0.0, [0], 0.0, 1.0, np.array([0.0]), np.array([10.0]))
    assert len(pieces) == 2
    assert pieces[0].low == 0.0 and pieces[0].high == pytest.approx(0.50025, abs=2 * SEARCH_TOL)
    assert pieces[1].low == pytest.approx(0.50075, abs=2 * SEARCH_TOL) and pieces[1].high == 1.0
