"""The best achievable trajectory on a 1-D self-motion manifold: the dynamic programme against exhaustive search,
its configurations played back through the harness, and no stepwise run within the step limits beating it by
more than its bound."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from redbench.analysis.best_achievable import NotAvailable, _states, converged, solve
from redbench.method.registry import make_method
from redbench.problem.catalog import load_problem
from redbench.running.cell import harness_series
from redbench.running.simulate import Trajectory, simulate
from tests.test_bad_input_cli import ROOT, S1_TEXT


def _exhaustive(problem, thetas: list[np.ndarray], objective: str, scale: float = 1.0) -> float:
    """Every sequence of the given θs values at samples 1 … N, each configuration from the manifold, kept only
    if every joint's step is within ``scale`` times its velocity limit: the best min clearance (over every sample,
    or over samples 1 … N), or the least Σ H_v."""
    robot = problem.robot
    manifold = robot.manifold(problem.task_space)
    branch = manifold.branch_of(problem.q0)
    v_max = scale * problem.limits.velocity
    # the planar 3R's ±π limits are a full turn (the paper gives none): any angle is one within them, and a step
    # is the shorter way round
    full_turn = np.array([True, True, True])

    def within(q):
        return bool(np.all((q >= robot.q_lower - 1e-12) & (q <= robot.q_upper + 1e-12) | full_turn))

    def step(a, b):
        d = b - a
        return np.abs(np.where(full_turn, (d + np.pi) % (2 * np.pi) - np.pi, d))
    times = problem.samples.times
    ev = problem.distances()
    point = np.zeros(3)
    lam, k_p = problem.criterion.lam, problem.criterion.k_p

    def measure(q):
        d_min, clearance, _ = ev.measure(q, robot.task_frame_id, point)
        return clearance, (k_p * (d_min - lam) ** 2 if d_min <= lam else 0.0)

    states = []
    for k in range(1, len(times)):
        target = problem.sample_target(problem.samples, k)
        row = []
        for theta in thetas[k - 1]:
            pt = manifold.configuration(target, np.array([theta]), branch, near=problem.q0)
            row.append(pt.q if pt.feasible and within(pt.q) else None)
        states.append(row)
    c0, h0 = measure(problem.q0)
    best = -np.inf if objective.startswith("max_min") else np.inf
    for sequence in itertools.product(*(range(len(row)) for row in states)):
        qs = [problem.q0] + [states[k][i] for k, i in enumerate(sequence)]
        if any(q is None for q in qs):
            continue
        if any(np.any(step(a, b) > v_max * (times[k + 1] - times[k]) + 1e-12) for k, (a, b) in
               enumerate(zip(qs, qs[1:]))):
            continue
        values = [measure(q) for q in qs[1:]]
        if objective == "max_min_clearance":
            best = max(best, min([c0] + [c for c, _ in values]))
        elif objective == "max_min_clearance_after_q0":
            best = max(best, min(c for c, _ in values))
        else:
            best = min(best, h0 + sum(h for _, h in values))
    return best


@pytest.mark.parametrize("scale", [1.0, 0.5])
@pytest.mark.parametrize("objective", ["max_min_clearance", "max_min_clearance_after_q0", "least_criterion"])
def test_the_dynamic_programme_equals_exhaustive_search_on_a_short_path(tmp_path, objective, scale):
    """S1 in 3 parts, 12 grid values of θ1 (and the 2 feasibility boundaries per sample) and a tight 2 rad/s
    velocity limit on θ1 (so the step limits bind), and half of it (the sensitivity to an assumed limit): 14³
    sequences searched one by one, every step the short way round (the 3R's joints are a full turn)."""
    scene = tmp_path / "short.toml"
    scene.write_text(S1_TEXT.replace("parts = 10", "parts = 3").replace(
        "[criterion]", "[limits]\nvelocity = [2.0, 10.0, 10.0]\n\n[criterion]"))
    problem = load_problem(scene)
    manifold = problem.robot.manifold("xy")
    # the DP's states: 12 grid values and the feasibility boundaries between them (2 at each sample here)
    thetas = _states(problem, manifold, manifold.branch_of(problem.q0), np.linspace(-np.pi, np.pi, 12))[0]
    assert [len(t) for t in thetas] == [14, 14, 14]
    dp = solve(problem, objective, 12, limit_scale=scale)
    assert dp.value == pytest.approx(_exhaustive(problem, thetas, objective, scale), abs=1e-12)
    assert np.isfinite(dp.value)


def test_on_s1_and_s2_the_optimum_after_q0_is_not_q0s_clearance():
    """On S1 and S2 the plain max-min is q0's own clearance (every method's at sample 0), so its gap is 0 for
    every method on the manifold; after q0 it is decided by the trajectory: 3.2575 mm on S1 and 11.0565 mm on S2 (a
    40 000-point dynamic programme on the reference kinematics, computed without the suite), above q0's: within the
    programme's convergence tolerance (0.1 mm of clearance), and not above the finer figure (a coarser grid holds
    fewer trajectories)."""
    from redbench.analysis.best_achievable import CLEARANCE_TOLERANCE_M

    for scene, q0_clearance, after in (("paper-s1", 0.5385e-3, 3.2575e-3), ("paper-s2", 6.9108e-3, 11.0565e-3)):
        problem = load_problem(scene)
        plain = converged(problem, "max_min_clearance")
        later = converged(problem, "max_min_clearance_after_q0")
        assert plain.value == pytest.approx(q0_clearance, abs=1e-7) == pytest.approx(plain.clearance[0], abs=1e-7)
        assert after - CLEARANCE_TOLERANCE_M <= later.value <= after + 1e-7
        assert later.value > plain.value + 2e-3


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2", "window"])
def test_the_optimum_played_back_through_the_harness_gives_its_figures(scene):
    problem = load_problem(scene)
    for objective in ("max_min_clearance", "max_min_clearance_after_q0", "least_criterion"):
        optimum = solve(problem, objective, 200)
        n = len(optimum.q)
        series = harness_series(problem, Trajectory(problem.samples, optimum.q, np.zeros(n)), np.zeros(n))
        steps = np.abs(np.diff(optimum.q, axis=0)) / np.diff(problem.samples.times)[:, None]
        assert np.all(steps <= optimum.velocity_limits + 1e-9)  # the step limits it claims to obey
        if objective == "max_min_clearance":
            assert series.clearance.min() == pytest.approx(optimum.value, abs=1e-12)
        elif objective == "max_min_clearance_after_q0":
            assert series.clearance[1:].min() == pytest.approx(optimum.value, abs=1e-12)
        else:
            assert series.h.sum() == pytest.approx(optimum.value, rel=1e-12, abs=1e-12)


def _stepwise_within_the_best(problem, objectives) -> list[str]:
    """Where a stepwise run that obeys the step limits beats the converged optimum by more than its bound (after
    q0: by more than its bound and the programme's 0.1 mm convergence tolerance; on iiwa-pose, where θs is the arm
    angle and not a joint, the 1921-point grid of ψ misses by 0.054 mm the trajectory the stepwise method finds
    after q0: what the bound, a convergence estimate and not a proof, allows)."""
    from redbench.analysis.best_achievable import CLEARANCE_TOLERANCE_M

    trajectory = simulate(problem, make_method("stepwise", problem))
    n = len(trajectory.q)
    series = harness_series(problem, trajectory, np.zeros(n))
    bad = []
    landscapes: list = []  # the states, shared by the objectives
    for objective in objectives:
        optimum = converged(problem, objective, landscapes=landscapes)
        steps = np.abs(np.diff(trajectory.q, axis=0)) / np.diff(trajectory.samples.times)[:, None]
        if np.any(steps > optimum.velocity_limits + 1e-9):
            continue  # faster than the optimum may go: flagged in the report, not compared
        bound = 0.0 if np.isnan(optimum.bound) else optimum.bound
        if objective == "max_min_clearance" and series.clearance.min() > optimum.value + bound + 1e-12:
            bad.append(f"{problem.name}: clearance {series.clearance.min()} > {optimum.value} + {bound}")
        after = series.clearance[1:].min()
        if objective == "max_min_clearance_after_q0" and after > optimum.value + bound + CLEARANCE_TOLERANCE_M:
            bad.append(f"{problem.name}: clearance after q0 {after} > {optimum.value} + {bound} + tolerance")
        if objective == "least_criterion" and series.h.sum() < optimum.value - bound - 1e-12:
            bad.append(f"{problem.name}: Σ H_v {series.h.sum()} < {optimum.value} − {bound}")
    return bad


@pytest.mark.parametrize("scene, objectives", [
    ("paper-s1", ("max_min_clearance", "max_min_clearance_after_q0", "least_criterion")),
    ("paper-s2", ("max_min_clearance", "max_min_clearance_after_q0", "least_criterion")),
    ("paper-s2-lambda40", ("max_min_clearance", "least_criterion")), ("window", ("max_min_clearance",
                                                                                "least_criterion")),
    ("panda-pose", ("max_min_clearance",)), ("ur5-rail-window", ("max_min_clearance",)),
    ("panda-shelf", ("max_min_clearance",)), ("iiwa-pose", ("max_min_clearance", "max_min_clearance_after_q0")),
])
def test_no_stepwise_run_within_the_step_limits_beats_the_optimum(scene, objectives):
    assert _stepwise_within_the_best(load_problem(scene), objectives) == []


@pytest.mark.slow
def test_no_stepwise_run_beats_the_optimum_on_60_family_instances():
    """The first 60 instances of planar3r-near-path (200 took two minutes of the suite's ten on an empty cache; the
    main job's `redbench best` checks the first 200 of the committed store, and the report counts any cell above
    its optimum)."""
    bad = []
    for i in range(60):
        bad += _stepwise_within_the_best(load_problem(f"planar3r-near-path#{i}"), ("max_min_clearance",))
    assert bad == []


@pytest.mark.parametrize("instance", [579, 562])
def test_a_stepwise_run_that_passes_pi_does_not_beat_the_optimum(instance):
    """planar3r-near-path#579 and #562, found when every instance was compared: the stepwise method's θ1 passes π
    (3.67 and 3.21 rad; the 3R's ±π limits are a full turn written where the paper gives none), and the programme,
    held within [−π, π] and measuring steps without wrapping, gave −2.29 mm (a collision) and 6.19 mm against
    the stepwise run's 10.12 and 6.58 mm. Read modulo 2π it finds them; its θ1 passes π too."""
    problem = load_problem(f"planar3r-near-path#{instance}")
    assert _stepwise_within_the_best(problem, ("max_min_clearance", "max_min_clearance_after_q0")) == []
    optimum = converged(problem, "max_min_clearance")
    assert optimum.q[:, 0].max() > np.pi
    assert optimum.value > 0.0065


def test_no_best_achievable_without_a_one_dimensional_manifold():
    with pytest.raises(NotAvailable, match="no 1-D analytic self-motion manifold"):
        solve(load_problem("panda-spheres"), "max_min_clearance", 50)


def test_redbench_best_stores_the_optima_and_the_report_shows_every_gap(tmp_path, capsys):
    """Through the command line: the optima go into the store (readable after) and the report's table gives,
    per method, min clearance, the gap (best − it) and Σ H_v over the best's, from the stored cells; on a scene
    without a 1-D manifold (panda-spheres in 6 parts) the certified achievable trajectory instead, with each
    method's shortfall (the bound − its min clearance after q0)."""
    from redbench.cli import main
    from redbench.reporting.report import build_report
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix
    from redbench.running.store import Store

    spheres = tmp_path / "spheres-short.toml"
    spheres.write_text((ROOT / "robots" / "scenes" / "panda-spheres.toml").read_text().replace(
        "parts = 100", "parts = 6").replace('name = "panda-spheres"', 'name = "spheres-short"'))
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s2", "spheres-short.toml"]\n'
                      'methods = ["stepwise", "gpm"]\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    assert main(["best", str(tmp_path / "out"), "--starts", "2"]) == 0
    printed = capsys.readouterr().out
    # paper-s2's three objectives, and again at 0.2 and 0.5 of its assumed velocity limits; the short scene's bound
    assert "spheres-short" in printed and "not available" in printed and "10 optima stored" in printed
    assert "certified_min_clearance_after_q0" in printed and "at least, best of" in printed
    store = Store(tmp_path / "out", readonly=True)
    optima = {(o["scene"], o["objective"]): o for o in store.optima()}
    cells = {(c["scene"], c["method"]): c for c in store.cells()}
    store.close()
    best = optima[("paper-s2", "max_min_clearance")]
    assert best["q"].shape == (21, 3) and best["clearance"].min() == pytest.approx(best["value"])
    text = build_report(tmp_path / "out")[0].read_text()
    assert "## Best achievable" in text
    gpm = cells[("paper-s2", "gpm")]["metrics"]
    s2 = text[text.index("Scene paper-s2: the best achievable"):]
    row = next(line for line in s2.splitlines() if line.startswith("| gpm |") and "off the path" in line)
    gap = (best["value"] - gpm["min_clearance_m"]) * 1e3
    ratio = gpm["sum_H"] / optima[("paper-s2", "least_criterion")]["value"]
    assert f"| {gap:.3g} |" in row and f"| {ratio:.3g} |" in row
    bound = optima[("spheres-short", "certified_min_clearance_after_q0")]
    assert bound["clearance"][1:].min() == bound["value"] and bound["grid"] == 2  # the starts
    section = text[text.index("Scene spheres-short: at least this good is achievable"):]
    ok = [method for (scene, method), c in cells.items() if scene == "spheres-short" and c["status"] == "ok"]
    assert "gpm" in ok
    for method in ok:
        mine = cells[("spheres-short", method)]["metrics"]["min_clearance_after_q0_m"]
        row = next(line for line in section.splitlines() if line.startswith(f"| {method} |"))
        assert f"| {mine * 1e3:.4g} | {(bound['value'] - mine) * 1e3:.3g} |" in row


def test_a_familys_gap_to_the_best_achievable_is_reported(tmp_path):
    """Six planar instances × stepwise and gpm with their optima: the family table counts the instances and
    the comparable cells (stepwise: exact; gpm: off the path, flagged), and its median gap is recomputed."""
    from redbench.analysis.store_optima import store_optima
    from redbench.reporting.report import build_report
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix
    from redbench.running.store import Store

    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["planar3r-near-path:6"]\n'
                      'methods = ["stepwise", "gpm"]\nseries = 0\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    rows = store_optima(tmp_path / "out", instances=6)
    assert sum("value" in r for r in rows) == 18  # 6 instances × 3 objectives (a family's: no sensitivity)
    store = Store(tmp_path / "out", readonly=True)
    best = {o["scene"]: o["value"] for o in store.optima() if o["objective"] == "max_min_clearance"}
    after = {o["scene"]: o["value"] for o in store.optima() if o["objective"] == "max_min_clearance_after_q0"}
    stepwise = [c for c in store.cells() if c["method"] == "stepwise"]
    gaps = [best[c["scene"]] - c["metrics"]["min_clearance_m"] for c in stepwise]
    gaps_after = [after[c["scene"]] - c["metrics"]["min_clearance_after_q0_m"] for c in stepwise]
    store.close()
    build_report(tmp_path / "out")
    text = (tmp_path / "out" / "appendix.md").read_text()  # a family's gap tables are in the appendix
    section = text[text.index("gap to the best achievable min clearance on the instances"):]
    row = next(line for line in section.splitlines() if line.startswith("| stepwise | 6 | 6 |"))
    assert f"| {np.median(gaps) * 1e3:.3g} [" in row and row.rstrip().endswith("| 0 |")  # none above the best
    assert f"| {np.median(gaps_after) * 1e3:.3g} [" in row  # after q0, recomputed from the stored figures
    assert "| gpm | 6 | 0 |" in section  # not one gpm cell tracks exactly: none comparable
    assert (tmp_path / "out" / "figures" / "family_planar3r-near-path_best_gap.png").is_file()
    # the paired view: gpm is never comparable, so never at the best; stepwise is where its gap ≤ 0.1 mm
    at_best = sum(g <= 1e-4 for g in gaps)
    paired = section[section.index("paired by instance"):]
    assert f"| gpm | 6 | 0 | {at_best} | 0 | {6 - at_best} |" in paired
    assert (tmp_path / "out" / "figures" / "family_planar3r-near-path_best_gap_paired.png").is_file()


def test_a_scene_with_no_trajectory_within_the_limits_stores_no_number(tmp_path):
    """A velocity limit so tight that no trajectory keeps up with the path: the optimum is NaN, and redbench best
    says so and stores nothing (a NaN would read back as NULL), so the report and the explorer show no gap."""
    from redbench.analysis.store_optima import store_optima
    from redbench.reporting.report import build_report
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix
    from redbench.running.store import Store

    scene = tmp_path / "tight.toml"
    scene.write_text(S1_TEXT.replace("[criterion]", "[limits]\nvelocity = [0.01, 0.01, 0.01]\n\n[criterion]"))
    assert np.isnan(solve(load_problem(scene), "max_min_clearance", 50).value)
    matrix = tmp_path / "m.toml"
    matrix.write_text(f'name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["{scene}"]\nmethods = ["gpm"]\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    rows = store_optima(tmp_path / "out")  # the scene file found through the run's matrix file
    assert [r.get("reason", "") for r in rows][0].startswith("no trajectory on q0's branch"), rows
    store = Store(tmp_path / "out", readonly=True)
    assert store.optima() == []
    store.close()
    assert "## Best achievable" not in build_report(tmp_path / "out")[0].read_text()


@pytest.mark.parametrize("scene", ["paper-s1", "window", "ur5-rail-window", "ur5-rail-clutter#7"])
def test_the_vectorised_manifolds_reach_the_target_by_pinocchio_fk_and_agree_with_the_scalar_form(scene):
    """``configurations`` (one call over many θs) against Pinocchio FK at every feasible row (the task point or
    pose reached to 1e-9), and feasible exactly where :meth:`configuration` is, with the same angles."""
    import pinocchio as pin

    problem = load_problem(scene)
    robot, manifold = problem.robot, problem.robot.manifold(problem.task_space)
    s = manifold.self_motion[0]
    rng = np.random.default_rng(3)
    thetas = rng.uniform(robot.q_lower[s] - 0.1, robot.q_upper[s] + 0.1, 120)
    near = problem.q0 + rng.normal(0.0, 2.0, (120, robot.nq))
    feasible_rows = 0
    for k in (1, len(problem.samples.times) // 2, len(problem.samples.times) - 1):
        target = problem.sample_target(problem.samples, k)
        for branch in manifold.branches:
            many = manifold.configurations(target, thetas, branch, near)
            for i, theta in enumerate(thetas):
                point = manifold.configuration(target, np.array([theta]), branch, near=near[i])
                assert point.feasible == bool(np.isfinite(many[i, 0]))
                if not point.feasible:
                    continue
                feasible_rows += 1
                np.testing.assert_allclose(many[i], point.q, atol=1e-12)
                placement = robot.frame_placement(many[i])
                if isinstance(target, pin.SE3):
                    assert np.max(np.abs(pin.log6(target.actInv(placement)).vector)) < 1e-9
                else:
                    assert np.max(np.abs(placement.translation[:len(target)] - target)) < 1e-9
    assert feasible_rows > 100


def test_a_cell_that_leaves_q0s_branch_is_not_compared_with_its_optimum():
    """The optimum is q0's branch's: a QP cell whose stored configurations flip the 3R's elbow is flagged, the
    stepwise method (which holds the branch by construction) is not; a cell without a series is flagged too."""
    import pandas as pd

    from redbench.reporting.best_gaps import cell_gaps
    from redbench.running.metrics import Series

    problem = load_problem("paper-s1")
    manifold = problem.robot.manifold("xy")
    branch = manifold.branch_of(problem.q0)
    target = problem.sample_target(problem.samples, 1)
    theta = np.array([problem.q0[0]])
    flipped = manifold.configuration(target, theta, -branch).q
    assert flipped is not None and manifold.branch_of(flipped) != branch
    n = len(problem.samples.times)
    qs = np.tile(problem.q0, (n, 1))
    qs[1] = flipped
    series = {"flips": Series(problem.samples.times, qs, *(np.zeros((n, 3)),) * 2, *(np.zeros(n),) * 3,
                              np.zeros(n, int), np.zeros(n))}

    class View:
        class store:  # noqa: N801 - the one method cell_gaps reads
            @staticmethod
            def series(key):
                return series.get(key)

    common = {"status": "ok", "scene": "paper-s1", "steps": n - 1, "max_tracking_error_m": 0.0,
              "max_orientation_error_rad": float("nan"), "speed_limit_ratio": 0.5, "min_clearance_m": 1e-3,
              "sum_H": 1.0}
    cells = pd.DataFrame([{**common, "method": "qp", "resolved_params": "{}", "key": "flips", "label": "qp"},
                          {**common, "method": "gpm", "resolved_params": "{}", "key": "none", "label": "gpm"},
                          {**common, "method": "stepwise", "resolved_params": "{}", "key": "s", "label": "stepwise"}])
    optima = {"paper-s1": {"max_min_clearance": {"value": 5e-4, "clearance": [0.0] * n, "bound": 0.0},
                           "least_criterion": {"value": 1.0}}}
    why = dict(zip(cells.label, cell_gaps(cells, optima, View()).why))
    assert why["qp"].startswith("NO: leaves q0's branch at sample 1")
    assert why["gpm"].startswith("NO: its branch is not checked")
    assert why["stepwise"] == "yes"


def _scripted_convergence(monkeypatch, values: dict[int, float]):
    """``converged`` on a scripted optimum per grid size (no dynamic programme): its stopping rule alone."""
    from redbench.analysis import best_achievable as ba

    class Level:
        def refined(self):
            return Level()

    def solve(problem, objective, grid, landscape, limit_scale=1.0):
        return ba.Optimum(objective, values[grid], grid, float("nan"), np.zeros((1, 1)), np.zeros(1), np.zeros(1),
                          np.zeros(1), "test")

    monkeypatch.setattr(ba, "solve", solve)
    monkeypatch.setattr(ba, "_landscape", lambda problem, points: (Level(), None))
    return ba.converged(None, "max_min_clearance", start=100)


def test_one_agreement_does_not_stop_the_refinement(monkeypatch):
    """panda-pose's sequence: the 100- and 199-point grids agree on 52.9 mm, both missing the corridor that gives
    90.9 mm from 397 points on. Two agreements are needed: the result is the 793-point grid's 90.87 mm, its
    bound the last change (0.03 mm); stopping after one agreement would give 52.9 mm."""
    optimum = _scripted_convergence(monkeypatch, {100: 0.0529, 199: 0.0529, 397: 0.0909, 793: 0.09087,
                                                  1585: 0.09087, 3169: 0.09087})
    assert optimum.grid == 1585 and optimum.value == pytest.approx(0.09087)
    assert optimum.bound == pytest.approx(0.0)
    optimum = _scripted_convergence(monkeypatch, {100: 0.0529, 199: 0.0529, 397: 0.0909, 793: 0.09087,
                                                  1585: 0.09090, 3169: 0.09090})
    assert optimum.grid == 1585 and optimum.bound == pytest.approx(3e-5)


def test_the_first_grid_is_at_most_half_the_self_motion_joints_step_apart():
    """panda-pose: q7 (the self-motion joint) at its velocity limit moves v·dt per sample; the first grid's spacing
    over q7's limits is at most half of that (by hand from the robot's limits and the scene's samples), which
    needs more than the default 100 points here."""
    import redbench
    from redbench.analysis.best_achievable import START_GRID, first_grid, velocity_limits

    problem = redbench.load_problem("panda-pose")
    v, _ = velocity_limits(problem)
    dt = float(np.min(np.diff(problem.samples.times)))
    span = problem.robot.q_upper[6] - problem.robot.q_lower[6]
    points = first_grid(problem)
    assert points > START_GRID
    assert span / (points - 1) <= 0.5 * v[6] * dt
    assert span / (points - 2) > 0.5 * v[6] * dt * 0.99  # and not needlessly finer


def test_a_cell_within_the_bound_of_the_best_is_not_counted_above_it():
    """Above the best means gap < −bound − 1 nm: a cell 0.5 bound above the best (the optimum's own convergence
    estimate) is not counted, one 2 bounds above is, and without a bound only what exceeds the 1 nm a cell may lie
    off the manifold counts."""
    from redbench.reporting.best_gaps import above_the_best

    bound = np.array([1e-5, 1e-5, 1e-5, 0.0, 0.0])
    gap = np.array([-0.5e-5, -2e-5, 3e-3, -0.5e-9, -2e-9])
    assert above_the_best(gap, bound) == 2


def test_a_comparable_cell_above_an_optimum_is_said_to_be_so():
    """A comparable cell 0.05 mm above the optimum after q0 (bound 0): the table says the grid missed it, within the
    0.1 mm convergence tolerance; 0.5 mm above: beyond the tolerance, the optimum is wrong; a cell within the bound,
    or not comparable, gets no note."""
    from collections import namedtuple

    from redbench.reporting.best_gaps import _above_note

    G = namedtuple("G", "comparable gap_m gap_after_q0_m")
    clear, after = {"bound": 0.0}, {"bound": 2e-5}
    assert "missed this trajectory (within its 0.1 mm" in _above_note(G(True, 0.0, -5e-5), clear, after)
    assert "the best after q0 by 0.05 mm" in _above_note(G(True, 0.0, -5e-5), clear, after)
    assert "the optimum is wrong" in _above_note(G(True, 0.0, -5e-4), clear, after)
    assert _above_note(G(True, 0.0, -1e-5), clear, after) == ""  # within the bound
    assert _above_note(G(False, -1e-3, -1e-3), clear, after) == ""



@pytest.mark.parametrize("scene", ["paper-s2", "ur5-rail-window"])
def test_a_refined_grid_reusing_its_parents_boundaries_finds_what_a_fresh_grid_finds(scene):
    """The refined landscape keeps its parent's feasibility boundaries and shares each sample's allowed steps
    between objectives; a landscape built from scratch on the same grid (every boundary searched again, every
    step checked again) gives the same optima, to 1e-12 (a reused boundary was found in the parent's wider
    bracket: the same θs to about 1e-15 of the bracket)."""
    from redbench.analysis.best_achievable import OBJECTIVES, Landscape, _landscape

    problem = load_problem(scene)
    coarse = _landscape(problem, 41)[0]
    for objective in OBJECTIVES:
        solve(problem, objective, 0, coarse)  # the parent's boundaries searched
    refined = coarse.refined().refined()
    fresh = Landscape(problem, coarse.manifold, coarse.branch, refined.grid)
    for objective in OBJECTIVES:
        a, b = solve(problem, objective, 0, refined), solve(problem, objective, 0, fresh)
        assert np.isfinite(a.value)
        assert a.value == pytest.approx(b.value, rel=1e-12, abs=1e-12)
        assert np.abs(a.q - b.q).max() < 1e-9
    parent_boundaries = np.concatenate([coarse._boundaries_at(k)[0] for k in range(len(coarse.targets))])
    kept = np.concatenate([refined._boundaries_at(k)[0] for k in range(len(refined.targets))])
    assert np.isin(kept, parent_boundaries).sum() > 10  # the reuse happened
