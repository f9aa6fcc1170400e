"""The KUKA iiwa on its arm-angle manifold, checked against independent computations: FK written by hand from
KUKA's Denavit–Hartenberg table against Pinocchio's on the URDF; the closed form against Pinocchio FK over
uniform configurations; Shimizu's reference plane (θ3 = 0 ⇔ ψ ∈ {0, π}); the tangent against finite
differences; the feasible interval against a fine scan; the best achievable's joint-windowed predecessors
against every predecessor."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from redbench.analysis import best_achievable
from redbench.method.registry import make_method
from redbench.problem.catalog import load_problem
from redbench.robots import load_robot
from redbench.robots.conformance import check_robot
from redbench.robots.iiwa_ik import iiwa_ik_many
from redbench.running.simulate import simulate

SCENES = Path(__file__).resolve().parents[1] / "robots" / "scenes"
# KUKA LBR iiwa 14 R820: α_i, d_i (m) of A_i = Rz(θ_i) Tz(d_i) Rx(α_i), the flange 0.126 m past the wrist
DH = ((-math.pi / 2, 0.36), (math.pi / 2, 0.0), (math.pi / 2, 0.42), (-math.pi / 2, 0.0), (-math.pi / 2, 0.40),
      (math.pi / 2, 0.0), (0.0, 0.126))


def _fk_by_hand(q) -> np.ndarray:
    """The flange's 4 × 4 placement from the DH table, one matrix per joint."""
    T = np.eye(4)
    for (alpha, d), theta in zip(DH, q):
        c, s, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        T = T @ np.array([[c, -s * ca, s * sa, 0.0], [s, c * ca, -c * sa, 0.0], [0.0, sa, ca, d], [0, 0, 0, 1.0]])
    return T


@pytest.fixture(scope="module")
def iiwa():
    return load_robot("iiwa")


def _uniform(robot, n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(robot.q_lower, robot.q_upper, size=(n, robot.nq))


def test_pinocchio_on_the_urdf_is_kukas_dh_table_by_hand(iiwa):
    for q in _uniform(iiwa, 200):
        assert np.max(np.abs(iiwa.frame_placement(q).homogeneous - _fk_by_hand(q))) < 1e-12


def test_the_velocity_limits_are_kukas_not_the_urdfs_placeholder(iiwa):
    assert np.allclose(np.degrees(iiwa.v_max), [85, 85, 100, 75, 130, 135, 135], atol=0.01)
    assert np.allclose(iiwa.limits.velocity, iiwa.v_max)


def test_every_uniform_configuration_is_found_again_on_its_branch(iiwa):
    """2000 uniform configurations: q from its pose, its own arm angle and branch (≥ 99.9 %); every branch's
    solution at that arm angle reaches the pose by Pinocchio FK to 1e-12."""
    manifold = iiwa.manifold("pose")
    found, worst = 0, 0.0
    configurations = _uniform(iiwa, 2000, seed=1)
    for q in configurations:
        pose = iiwa.frame_placement(q)
        psi = manifold.coordinate(q)
        for branch in manifold.branches:
            point = manifold.configuration(pose, psi, branch)
            if not point.feasible:
                continue
            worst = max(worst, float(np.max(np.abs(pin.log6(pose.actInv(iiwa.frame_placement(point.q))).vector))))
            if branch == manifold.branch_of(q):
                found += np.max(np.abs(point.q - q)) < 1e-6
    assert found >= 0.999 * len(configurations)
    assert worst < 1e-12


@pytest.mark.parametrize("joint", [1, 5])  # θ2 = 0: the shoulder singular set; θ6 = 0: the wrist's
def test_on_the_shoulder_and_wrist_singular_sets_near_picks_the_undetermined_angle(iiwa, joint):
    manifold = iiwa.manifold("pose")
    for q in _uniform(iiwa, 200, seed=6):
        q[joint] = 0.0
        pose = iiwa.frame_placement(q)
        point = manifold.configuration(pose, manifold.coordinate(q), manifold.branch_of(q), near=q)
        assert point.feasible and np.max(np.abs(point.q - q)) < 1e-6
        assert np.max(np.abs(pin.log6(pose.actInv(iiwa.frame_placement(point.q))).vector)) < 1e-11


def test_arm_angle_zero_or_pi_is_shimizus_reference_plane_theta3_zero(iiwa):
    manifold = iiwa.manifold("pose")
    for q in _uniform(iiwa, 100, seed=2):
        q[2] = 0.0
        psi = float(manifold.coordinate(q)[0])
        assert min(abs(psi), abs(abs(psi) - math.pi)) < 1e-9
        q[2] = 0.5
        assert min(abs(float(manifold.coordinate(q)[0])), abs(abs(float(manifold.coordinate(q)[0])) - math.pi)) > 1e-3


def test_the_tangent_equals_central_differences_of_the_closed_form(iiwa):
    manifold = iiwa.manifold("pose")
    h = 1e-6
    for q in _uniform(iiwa, 30, seed=3):
        pose, psi, branch = iiwa.frame_placement(q), manifold.coordinate(q), manifold.branch_of(q)
        ahead, behind = manifold.configuration(pose, psi + h, branch), manifold.configuration(pose, psi - h, branch)
        tangent = manifold.tangent(q)
        if not (ahead.feasible and behind.feasible) or tangent is None:
            continue
        assert np.max(np.abs((ahead.q - behind.q) / (2 * h) - tangent)) < 1e-6 * max(1.0, np.max(np.abs(tangent)))


def test_the_feasible_interval_is_the_piece_a_fine_scan_finds(iiwa):
    """The interval around q's arm angle against an independent 2e-5 rad scan of the closed form."""
    manifold = iiwa.manifold("pose")
    scan = np.linspace(-math.pi, math.pi, int(2 * math.pi / 2e-5) + 1)
    for q in _uniform(iiwa, 6, seed=4):
        pose, psi, branch = iiwa.frame_placement(q), float(manifold.coordinate(q)[0]), manifold.branch_of(q)
        interval = manifold.feasible_interval(pose, near=psi, branch=branch)
        ok = np.isfinite(iiwa_ik_many(pose.rotation, pose.translation, scan, branch, manifold.d_wf, iiwa.q_lower,
                                      iiwa.q_upper)[:, 0])
        i = int(np.argmin(np.abs(scan - psi)))
        assert ok[i] and interval.contains(psi)
        low, high = i, i
        while low > 0 and ok[low - 1]:
            low -= 1
        while high < len(scan) - 1 and ok[high + 1]:
            high += 1
        assert interval.low == pytest.approx(scan[low], abs=3e-5)
        assert interval.high == pytest.approx(scan[high], abs=3e-5)


def test_targets_out_of_reach_or_at_the_shoulder_have_no_solution(iiwa):
    manifold = iiwa.manifold("pose")
    psi = np.linspace(-math.pi, math.pi, 7)
    for position in ([2.0, 0.0, 0.5], [0.0, 0.0, 0.36 + 0.126]):  # beyond reach; the wrist at the shoulder
        pose = pin.SE3(np.diag([1.0, -1.0, -1.0]), np.array(position))  # flange pointing down
        for branch in manifold.branches:
            assert np.all(np.isnan(manifold.configurations(pose, psi, branch)))
        assert manifold.feasible_interval(pose) is None


def test_the_iiwa_conforms():
    assert check_robot(load_robot("iiwa"), samples=200) == []


@pytest.mark.parametrize("scene", ["iiwa-pose", "iiwa-shelf"])
def test_the_stepwise_method_tracks_exactly_on_the_arm_angle_manifold(scene):
    problem = load_problem(scene)
    trajectory = simulate(problem, make_method("stepwise", problem))
    manifold = problem.robot.manifold("pose")
    for k in range(0, len(trajectory.q), 10):
        target = problem.sample_target(problem.samples, k)
        reached = problem.robot.frame_placement(trajectory.q[k])
        assert np.max(np.abs(pin.log6(target.actInv(reached)).vector)) < 1e-9
        assert manifold.branch_of(trajectory.q[k]) == manifold.branch_of(problem.q0)


def test_the_joint_windowed_predecessors_give_the_optimum_of_every_predecessor(monkeypatch, tmp_path):
    """On the arm angle (not a joint) the dynamic programme looks only at predecessors within one joint's step
    limit (a necessary condition); allowing every predecessor gives the same optimum (iiwa-pose in 50 parts,
    161 grid values)."""
    scene = tmp_path / "iiwa-pose-50.toml"
    text = (SCENES / "iiwa-pose.toml").read_text()
    scene.write_text(text.replace("parts = 150", "parts = 50").replace('name = "iiwa-pose"', 'name = "iiwa-pose-50"'))
    problem = load_problem(scene)
    windowed = {o: best_achievable.solve(problem, o, 161).value for o in best_achievable.OBJECTIVES}

    def every(thetas, q, k, s, v_max, dt, turn=0.0):
        n, m = len(thetas[k - 1]), len(thetas[k])
        return np.zeros(m, int), np.full(m, n), np.arange(n)

    monkeypatch.setattr(best_achievable, "_predecessor_window", every)
    for objective, value in windowed.items():
        assert np.isfinite(value)
        assert best_achievable.solve(problem, objective, 161).value == pytest.approx(value, rel=1e-12, abs=1e-15)


def test_the_reference_with_the_wrist_straight_above_the_shoulder_is_world_x():
    """W straight above S: world z is parallel to u, so v is world x made perpendicular (module docstring): v = x,
    u × v = y; an elbow out along +x has ψ = 0, one along +y ψ = π/2 (by hand); just off the vertical (more
    than VERTICAL_EPS) world z is the reference again: z made perpendicular to a u leaning towards +x is −x, so ψ
    jumps by π across the vertical (a known limit, docs/limits.md)."""
    import math

    from redbench.robots.iiwa_ik import SHOULDER, arm_angle, reference

    u, v, w, length = reference(SHOULDER + np.array([0.0, 0.0, 0.5]))
    np.testing.assert_allclose(u, [0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(v, [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(w, [0.0, 1.0, 0.0], atol=1e-15)
    assert length == pytest.approx(0.5)
    wrist = SHOULDER + np.array([0.0, 0.0, 0.5])
    assert arm_angle(SHOULDER, SHOULDER + np.array([0.2, 0.0, 0.2]), wrist) == pytest.approx(0.0, abs=1e-12)
    assert arm_angle(SHOULDER, SHOULDER + np.array([0.0, 0.2, 0.2]), wrist) == pytest.approx(math.pi / 2)
    _, v_off, _, _ = reference(SHOULDER + np.array([1e-6, 0.0, 0.5]))
    np.testing.assert_allclose(v_off, [-1.0, 0.0, 0.0], atol=1e-5)
