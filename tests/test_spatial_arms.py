"""The spatial arms' analytic self-motion manifolds (Panda: q7; UR5 on a rail: the rail), checked
against Pinocchio's forward kinematics, finite differences, a dense scan of the feasible set and the
collision meshes; and the stepwise method on the spatial scenes, measured by the harness."""

import numpy as np
import pinocchio as pin
import pytest

import redbench
from redbench.method.registry import make_method
from redbench.robots import load_robot
from redbench.robots.panda_ik import panda_ik
from redbench.robots.ur5_rail import CAPSULES
from redbench.running.cell import harness_series
from redbench.running.metrics import compute_metrics

POSES = 10_000
Q4_COVERED_MAX = np.pi + np.arctan(0.384 / 0.0825) + np.arctan(0.316 / 0.0825) - 2 * np.pi  # −0.467 rad


def pose_errors(robot, q: np.ndarray, pose: pin.SE3) -> tuple[float, float]:
    """Position (m) and orientation (rad) error of FK(q) against ``pose``, by Pinocchio."""
    placement = robot.frame_placement(q)
    return (float(np.linalg.norm(placement.translation - pose.translation)),
            float(np.linalg.norm(pin.log3(pose.rotation.T @ placement.rotation))))


def coverage(robot, seed: int):
    """Over POSES random configurations q within the limits (so their poses are reachable): every
    solution of every branch at (FK(q), q's self-motion value) with its FK error, and whether some
    branch gives q back (to 1e-7)."""
    manifold = robot.manifolds["pose"]
    s = manifold.self_motion[0]
    rng = np.random.default_rng(seed)
    worst, covered, missed = 0.0, 0, []
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(POSES, robot.nq)):
        pose = robot.frame_placement(q)
        back = False
        for branch in manifold.branches:
            solution = manifold.configuration(pose, q[s:s + 1], branch, near=q).q
            if solution is None:
                continue
            worst = max(worst, *pose_errors(robot, solution, pose))
            back = back or float(np.max(np.abs(solution - q))) < 1e-7
        covered += back
        if not back:
            missed.append(q)
    return worst, covered / POSES, np.array(missed)


def test_panda_q7_manifold_against_pinocchio_fk():
    """Every solution reproduces its pose to 1e-10 m / 1e-10 rad, and the eight branches (He & Liu's four and the
    mirrored elbow's four) find every uniformly drawn configuration again; each mirrored-elbow configuration has
    q4 above He & Liu's range (q4 > −0.467), where their four branches alone found 86.55 %."""
    robot = load_robot("panda")
    worst, share, missed = coverage(robot, seed=1)
    print(f"panda: worst FK error {worst:.2e}, covered {share:.2%}, missed {len(missed)}")
    assert worst < 1e-10
    assert share >= 0.999  # measured 100 % of 10 000 (and of 30 000)
    manifold = robot.manifolds["pose"]
    rng = np.random.default_rng(4)
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(300, 7)):
        pose = robot.frame_placement(q)
        found = [b for b in manifold.branches
                 if (solution := manifold.configuration(pose, q[6:], b).q) is not None
                 and np.max(np.abs(solution - q)) < 1e-7]
        assert found and all((b >= 4) == (q[3] > Q4_COVERED_MAX) for b in found)


def _found_again(robot, q: np.ndarray, tolerance: float) -> tuple[bool, float]:
    """Whether some branch gives q back (to ``tolerance`` rad) from its pose, and the worst FK error of any."""
    manifold = robot.manifolds["pose"]
    s = manifold.self_motion[0]
    pose = robot.frame_placement(q)
    back, worst = False, 0.0
    for branch in manifold.branches:
        solution = manifold.configuration(pose, q[s:s + 1], branch, near=q).q
        if solution is not None:
            worst = max(worst, *pose_errors(robot, solution, pose))
            back = back or float(np.max(np.abs(solution - q))) < tolerance
    return back, worst


PANDA_Q4_FLAT = float(Q4_COVERED_MAX)


@pytest.mark.parametrize("name, joint, value", [
    ("panda", 3, PANDA_Q4_FLAT), ("panda", 4, np.pi / 2), ("panda", 4, -np.pi / 2), ("panda", 1, 1e-7),
    *[("panda", j, side) for j in range(7) for side in ("lower", "upper")],
    ("ur5-rail", 3, 0.0), ("ur5-rail", 3, -np.pi), ("ur5-rail", 3, np.pi),
    *[("ur5-rail", j, side) for j in (0, 1, 2, 4, 6) for side in ("lower", "upper")],
])
def test_the_analytic_manifolds_keep_their_boundaries(name, joint, value):
    """Configurations on a singular set or a joint limit (the Panda's flat shoulder–elbow–wrist triangle at
    q4 = −0.467, q5 = ±π/2, q2 ≈ 0, every joint at each limit; the UR5's straight and folded elbow and its joints
    at their limits) are found again: 98 % within 1e-6 rad (the rest lie where the IK's own conditioning is
    √ε), 100 % at a limit, and every solution reproduces its pose to 1e-10. Before the reach and limit
    tolerances: 31 % (Panda q4 = −0.467), 24 % (q5 = −π/2), 46–88 % at a limit, 63 % (UR5, straight elbow)."""
    robot = load_robot(name)
    rng = np.random.default_rng(11)
    configurations = rng.uniform(robot.q_lower, robot.q_upper, size=(400, robot.nq))
    if isinstance(value, str):
        configurations[:, joint] = robot.q_lower[joint] if value == "lower" else robot.q_upper[joint]
    else:
        configurations[:, joint] = value
    results = [_found_again(robot, q, 1e-6) for q in configurations]
    share = np.mean([back for back, _ in results])
    assert max(worst for _, worst in results) < 1e-10
    assert share >= (1.0 if isinstance(value, str) else 0.98), share


def test_the_ur5_wrist_singularity_returns_no_solution_rather_than_a_wrong_one():
    """At θ5 = 0 exactly (θ4 and θ6 about one axis) no branch may return a configuration off the pose: ``acos``'s
    √ε noise once let ``|sin θ5|`` pass the threshold with 2.1e-8 m of error; the ``atan2`` form returns None."""
    robot = load_robot("ur5-rail")
    rng = np.random.default_rng(12)
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(300, robot.nq)):
        q[5] = 0.0
        assert _found_again(robot, q, 1e-6)[1] < 1e-10


def test_degenerate_panda_targets_return_none_never_an_exception():
    """Targets whose construction is undetermined: the wrist point p6 on the shoulder p2 (L26 = 0), on the
    vertical through it (q2 = 0, q1 undetermined), the TCP at the origin: None or a solution on the pose, never
    an exception (once ``ZeroDivisionError``)."""
    from redbench.robots.panda_ik import A7, D1, D7E

    robot = load_robot("panda")
    rng = np.random.default_rng(13)
    for _ in range(200):
        rotation = pin.SE3.Random().rotation
        q7 = rng.uniform(robot.q_lower[6], robot.q_upper[6])
        angle = q7 - np.pi / 4
        x6 = rotation @ np.array([np.cos(angle), -np.sin(angle), 0.0])
        on_shoulder = np.array([0.0, 0.0, D1]) + D7E * rotation[:, 2] + A7 * x6
        above = on_shoulder + np.array([0.0, 0.0, rng.uniform(0.1, 0.6)])
        for position in (on_shoulder, above, np.zeros(3)):
            for branch in range(8):
                solution = panda_ik(rotation, position, q7, branch, robot.q_lower, robot.q_upper)
                if solution is not None:
                    assert max(pose_errors(robot, solution, pin.SE3(rotation, position))) < 1e-10


def test_panda_ik_degrades_gracefully_near_q2_zero():
    """Within |q2| < 0.045 rad (where the paper falls back on the current q1) the solution still
    reproduces the pose to 1e-10: q1 comes from atan2 of a small but exact vector."""
    robot = load_robot("panda")
    rng = np.random.default_rng(7)
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(300, 7)):
        q[1] = rng.uniform(-0.045, 0.045)
        q[3] = min(q[3], -0.5)
        pose = robot.frame_placement(q)
        for branch in range(8):
            solution = panda_ik(pose.rotation, pose.translation, q[6], branch, robot.q_lower, robot.q_upper)
            if solution is not None:
                assert max(pose_errors(robot, solution, pose)) < 1e-10


def test_ur5_rail_manifold_against_pinocchio_fk():
    """The UR5's eight closed-form branches reproduce every pose to 1e-10 and cover every
    configuration (angles modulo 2π chosen near the configuration)."""
    robot = load_robot("ur5-rail")
    worst, share, missed = coverage(robot, seed=2)
    print(f"ur5-rail: worst FK error {worst:.2e}, covered {share:.2%}")
    assert worst < 1e-10 and share == 1.0 and len(missed) == 0


@pytest.mark.parametrize("name", ["panda", "ur5-rail"])
def test_manifold_tangent_matches_finite_differences(name):
    """``tangent(q)`` (the Jacobian's null vector) equals ``(G(θ + h) − G(θ − h)) / 2h`` on the branch,
    h = 1e-6, away from singularities (|T| ≤ 50)."""
    robot = load_robot(name)
    manifold = robot.manifolds["pose"]
    s = manifold.self_motion[0]
    rng = np.random.default_rng(3)
    checked = 0
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(200, robot.nq)):
        pose = robot.frame_placement(q)
        branch = manifold.branch_of(q)
        h = 1e-6
        plus = manifold.configuration(pose, q[s:s + 1] + h, branch, near=q).q
        minus = manifold.configuration(pose, q[s:s + 1] - h, branch, near=q).q
        tangent = manifold.tangent(q)
        if plus is None or minus is None or tangent is None or np.max(np.abs(manifold.configuration(
                pose, q[s:s + 1], branch, near=q).q - q)) > 1e-7:
            continue
        if np.abs(tangent).max() > 50:  # near a singularity the central difference is no reference
            continue
        np.testing.assert_allclose(tangent, (plus - minus) / (2 * h), rtol=1e-4, atol=1e-6)
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("name, scene", [("panda", "panda-pose"), ("ur5-rail", "ur5-rail-window")])
def test_feasible_interval_matches_a_dense_scan(name, scene):
    """The searched interval's ends are feasible, a step of 1e-9 beyond them is not (or is the joint
    limit), and a scan at 1 mrad (or 1 mm) finds no feasible value outside the interval's piece."""
    problem = redbench.load_problem(scene)
    manifold = problem.robot.manifold("pose")
    s = manifold.self_motion[0]
    branch = manifold.branch_of(problem.q0)
    lo, hi = float(problem.robot.q_lower[s]), float(problem.robot.q_upper[s])

    def feasible(target, x):
        return manifold.configuration(target, np.array([x]), branch).feasible

    for k in range(0, len(problem.samples), 25):
        target = problem.sample_target(problem.samples, k)
        interval = manifold.feasible_interval(target, near=float(problem.q0[s]), branch=branch)
        assert interval is not None
        assert feasible(target, interval.low) and feasible(target, interval.high)
        for end, outside in ((interval.low, interval.low - 1e-9), (interval.high, interval.high + 1e-9)):
            assert end in (lo, hi) or not feasible(target, outside)
        scan = np.arange(lo, hi, 1e-3)
        inside = np.array([feasible(target, x) for x in scan])
        piece = (scan >= interval.low) & (scan <= interval.high)
        assert inside[piece].all()
        # the piece is maximal: the scan values next to it, just outside, are infeasible
        for edge in (np.searchsorted(scan, interval.low) - 1, np.searchsorted(scan, interval.high, side="right")):
            if 0 <= edge < len(scan):
                assert not inside[edge]


def test_ur5_capsules_enclose_every_collision_mesh_vertex():
    """The fitted capsules of ur5_rail.CAPSULES contain every vertex of example-robot-data's UR5
    collision meshes (point-to-segment distance ≤ radius, computed here by hand)."""
    import example_robot_data

    ur5 = example_robot_data.load("ur5")
    base_height = 0.5  # base_link on the pedestal, in the carriage (rail) frame
    capsules = {link: (np.array(a), np.array(b), r) for link, _, a, b, r in CAPSULES}
    checked = 0
    for geometry in ur5.collision_model.geometryObjects:
        if not hasattr(geometry.geometry, "vertices"):
            continue
        link = geometry.name.rsplit("_", 1)[0]
        a, b, radius = capsules[link]
        vertices = np.array(geometry.geometry.vertices())
        vertices = (geometry.placement.rotation @ vertices.T).T + geometry.placement.translation
        if link == "base_link":
            vertices = vertices + [0.0, 0.0, base_height]
        t = np.clip((vertices - a) @ (b - a) / max((b - a) @ (b - a), 1e-300), 0.0, 1.0)
        distance = np.linalg.norm(vertices - (a + t[:, None] * (b - a)), axis=1)
        assert distance.max() <= radius, link
        checked += 1
    assert checked == 7


def test_locked_rail_leaves_the_window_target_out_of_reach():
    """As d2 in the paper's §4: with the rail held at q0's position no branch reaches the path's end."""
    problem = redbench.load_problem("ur5-rail-window")
    manifold = problem.robot.manifold("pose")
    end = problem.sample_target(problem.samples, len(problem.samples) - 1)
    assert all(manifold.configuration(end, problem.q0[:1], b).q is None for b in manifold.branches)
    interval = manifold.feasible_interval(end)
    assert interval is not None and interval.low > problem.q0[0] + 0.1


def _stepwise(scene: str, **params):
    problem = redbench.load_problem(scene)
    trajectory = redbench.simulate(problem, make_method("stepwise", problem, **params))
    series = harness_series(problem, trajectory, trajectory.step_seconds)
    return trajectory, series, compute_metrics(series, problem.robot.prismatic)


@pytest.mark.parametrize("scene", ["panda-pose", "panda-shelf", "ur5-rail-window"])
def test_stepwise_tracks_the_full_pose_exactly_and_stays_clear(scene):
    """Measured by the harness (Pinocchio FK, coal distances): end-pose error below 1e-9 m and 1e-9 rad
    at every sample with the analytic manifold, every link clear of every obstacle; the numeric manifold
    gives the same configurations to 1e-8."""
    analytic, series, metrics = _stepwise(scene)
    assert np.linalg.norm(series.end_point - series.target, axis=1).max() < 1e-9
    assert series.orientation_error.max() < 1e-9
    assert series.clearance.min() > 0.0 and metrics["collisions"] == 0
    numeric, numeric_series, _ = _stepwise(scene, manifold="numeric")
    assert np.abs(numeric.q - analytic.q).max() < 1e-8
    assert numeric_series.orientation_error.max() < 1e-8


@pytest.mark.reproduction
def test_spatial_report_reproduces_the_committed_stepwise_cells(tmp_path):
    """The stepwise cells of the spatial matrix, run afresh, equal results/spatial/cells.csv in every
    non-timing column; the report judges them (three scenes, every clause holds) and draws three views of each."""
    import pandas as pd

    from redbench.reporting.report import build_report
    from redbench.running.export import export
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix
    from tests.committed import assert_same_non_timing, committed_csv

    run_matrix(load_matrix("spatial", only="*/stepwise*"), tmp_path / "out", progress=False)
    fresh = export(tmp_path / "out", csv=tmp_path / "cells.csv")
    committed = committed_csv("results/spatial/cells.csv")
    committed = committed[committed.method == "stepwise"].reset_index(drop=True)
    fresh = pd.read_csv(tmp_path / "cells.csv")
    # 5 scenes × (analytic, numeric) + xarm7-reach and jaco2-reach (numeric only)
    assert len(fresh) == len(committed) == 12
    assert_same_non_timing(fresh, committed)
    md, _ = build_report(tmp_path / "out")
    text = md.read_text()
    text = text[text.index("## Beyond the paper"):]  # the spatial checks' table (not the answers' at the top)
    rows = [line for line in text.splitlines() if line.startswith(("| panda-pose", "| panda-shelf", "| ur5-rail"))]
    assert len(rows) == 3
    for row in rows:  # one verdict per clause: tracks exactly, every link clear (this one scene), same path
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        assert cells[2] == "holds" and cells[3].startswith("holds on this one scene") and cells[5] == "holds", row
    for scene in ("panda-pose", "panda-shelf", "ur5-rail-window"):
        assert (tmp_path / "out" / "figures" / f"three_views_{scene}.png").stat().st_size > 10_000


@pytest.mark.parametrize("name", ["panda", "ur5-rail"])
def test_the_feasible_interval_finds_every_piece_a_fine_scan_finds(name):
    """Over random poses, on q's branch: every feasible piece of θs that an independent scan every 5e-5 finds
    (and at least 2e-3 wide) is returned, ends to 1e-4, by ``feasible_interval`` asked at its midpoint; pieces
    narrower than the old 0.05 stride are among them (the strided search returned 26 of 349 Panda pieces and 7 of
    199 UR5 pieces wrong, spanning gaps or missing thin pieces)."""
    robot = load_robot(name)
    manifold = robot.manifolds["pose"]
    s = manifold.self_motion[0]
    fine = np.linspace(robot.q_lower[s], robot.q_upper[s], int((robot.q_upper[s] - robot.q_lower[s]) / 5e-5) + 1)
    rng = np.random.default_rng(21)
    checked, thin = 0, 0
    for q in rng.uniform(robot.q_lower, robot.q_upper, size=(40, robot.nq)):
        pose, branch = robot.frame_placement(q), manifold.branch_of(q)
        ok = np.isfinite(manifold.configurations(pose, fine, branch)[:, 0])  # the scalar form agrees (tested above)
        edges = np.flatnonzero(np.diff(ok.astype(int)))
        bounds = np.concatenate([[0], edges + 1, [len(ok)]])
        for first, end in zip(bounds[:-1], bounds[1:]):
            low, high = fine[first], fine[end - 1]
            if not ok[first] or high - low < 2e-3:
                continue
            got = manifold.feasible_interval(pose, near=0.5 * (low + high), branch=branch)
            assert got is not None and abs(got.low - low) < 1e-4 and abs(got.high - high) < 1e-4, (low, high, got)
            checked += 1
            thin += high - low < 0.05
    assert checked > 40 and thin > 0
