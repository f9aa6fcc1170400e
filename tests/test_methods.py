"""The compared methods on the paper's scenes, checked against independent computations."""

import math

import numpy as np
import pytest

from redbench.errors import MethodFailure, ParameterError
from redbench.method.registry import discover_methods, make_method
from redbench.problem.catalog import load_problem
from redbench.running.conformance import check_method
from redbench.running.simulate import simulate
from tests.handcalc import central_difference, fk_3r_joints, fk_window_joints, point_segment_distance

PLANAR_FK = {"planar3r": lambda q: fk_3r_joints(q), "window-manipulator": lambda q: fk_window_joints(q)[1:]}


def hand_end_point_errors_mm(problem, trajectory):
    fk = PLANAR_FK[problem.robot.name]
    return np.array([np.linalg.norm(fk(q)[-1] - x[:2]) * 1000 for q, x in zip(trajectory.q, trajectory.samples.points)])


def hand_dmin_3r(problem, q):
    centre = problem.scene.obstacles[0].centre[:2]
    pts = fk_3r_joints(q)
    return min(point_segment_distance(centre, pts[i], pts[i + 1]) for i in range(3))


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2", "paper-s2-lambda40", "window"])
def test_stepwise_tracks_exactly(scene):
    problem = load_problem(scene)
    trajectory = simulate(problem, make_method("stepwise", problem))
    assert len(trajectory.q) == problem.scene.parts + 1
    errors = hand_end_point_errors_mm(problem, trajectory)
    assert errors.max() < 1e-9, errors.max()


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2", "paper-s2-lambda40"])
def test_stepwise_keeps_every_link_clear_of_the_circle(scene):
    problem = load_problem(scene)
    trajectory = simulate(problem, make_method("stepwise", problem))
    radius = problem.scene.obstacles[0].radius
    assert min(hand_dmin_3r(problem, q) for q in trajectory.q) > radius


def _inside(point, box):
    (x0, x1), (y0, y1) = box
    return x0 < point[0] < x1 and y0 < point[1] < y1


def test_stepwise_window_never_overlaps_the_wall():
    problem = load_problem("window")
    trajectory = simulate(problem, make_method("stepwise", problem))
    walls = [((0.0, 0.24), (0.0, 0.8)), ((0.0, 0.24), (1.8, 2.8))]
    for q in trajectory.q:
        k, p, e, w = fk_window_joints(q)
        for a, b in ((k, p), (p, e), (e, w)):
            for s in np.linspace(0.0, 1.0, 400):
                assert not any(_inside(a + s * (b - a), box) for box in walls), (q, a, b)
        assert p[0] < 0.0  # the platform front stays outside the wall (D9 > 0)
    assert problem.robot.manifold("xy").feasible_interval(trajectory.samples.points[-1][:2]).contains(
        trajectory.q[-1][0])
    assert trajectory.q[-1][0] > 0.0  # the platform had to move: W_e is out of reach at d2 = 0


def test_stepwise_derivative_along_manifold_matches_finite_differences():
    problem = load_problem("paper-s2")
    method = make_method("stepwise", problem)
    method.reset(problem, problem.q0.copy())
    manifold = problem.robot.manifold("xy")
    w = fk_3r_joints(problem.q0)[-1]
    crit = problem.criterion
    for theta1 in (0.70, 0.78, 0.85):
        q = manifold.configuration(w, [theta1], 1).q
        d, grad_d = method.evaluator.d_min_and_gradient(q)
        analytic = method.self_motion_derivative(q, crit.gradient(d, grad_d))[0]

        def h_along(t):
            qq = manifold.configuration(w, [t[0]], 1).q
            return crit.value(hand_dmin_3r(problem, qq))

        fd = central_difference(h_along, np.array([theta1]), h=1e-7)[0]
        assert analytic == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_stepwise_large_step_is_shortened_not_nan():
    problem = load_problem("paper-s1")
    trajectory = simulate(problem, make_method("stepwise", problem, k=10.0))
    assert np.all(np.isfinite(trajectory.q))
    assert hand_end_point_errors_mm(problem, trajectory).max() < 1e-9
    assert all(q[2] > 0 for q in trajectory.q)  # branch e = +1 throughout


def test_stepwise_runs_on_the_panda_with_a_numeric_manifold():
    problem = load_problem("panda-spheres")
    trajectory = simulate(problem, make_method("stepwise", problem))
    errors = [np.linalg.norm(problem.robot.task_point(q) - x) for q, x in zip(trajectory.q, trajectory.samples.points)]
    assert max(errors) * 1000 < 1e-9
    assert min(problem.distances().clearance(q) for q in trajectory.q) > 0.0


def test_stepwise_configurations_lie_on_the_manifold_of_their_theta1():
    """Every configuration is G(W, θ1) on the branch of q0: θ2, θ3 follow from (W, θ1), so the
    scale factor k acts through θ1 (claim 7 itself is measured in the report)."""
    problem = load_problem("paper-s2")
    a = simulate(problem, make_method("stepwise", problem, k=0.0))
    manifold = problem.robot.manifold("xy")
    for q, x in zip(a.q[1:], a.samples.points[1:]):
        np.testing.assert_allclose(manifold.configuration(x[:2], q[:1], 1).q, q, atol=1e-12)


def test_gpm_null_space_term_raises_smallest_dmin():
    problem = load_problem("paper-s2")
    with_term = simulate(problem, make_method("gpm", problem))
    without = simulate(problem, make_method("gpm", problem, k=0.0))
    d_with = min(hand_dmin_3r(problem, q) for q in with_term.q)
    d_without = min(hand_dmin_3r(problem, q) for q in without.q)
    assert d_with > d_without + 0.005  # more than 5 mm farther


def test_gpm_open_loop_accumulates_error_and_clik_removes_it():
    problem = load_problem("paper-s2")
    open_loop = hand_end_point_errors_mm(problem, simulate(problem, make_method("gpm", problem)))
    clik = hand_end_point_errors_mm(problem, simulate(problem, make_method("gpm", problem, feedback=5.0)))
    assert open_loop[-1] > 0.1 and clik[-1] < open_loop[-1] / 2


def test_adaptive_k_null_term_is_psi_times_task_term():
    problem = load_problem("paper-gpm")
    method = make_method("gpm-adaptive", problem, psi=-0.6)
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    active = 0
    for k in range(1, 60):
        method.step(problem.target(samples.points[k]), samples.times[k], samples.period)
        null, task = np.linalg.norm(method.last_null_term), np.linalg.norm(method.last_task_term)
        if null > 0:
            assert null == pytest.approx(0.6 * task, rel=1e-9)
            active += 1
    assert active > 10


def test_adaptive_k_drops_the_term_where_the_projected_gradient_vanishes():
    problem = load_problem("paper-s2")
    method = make_method("gpm-adaptive", problem)
    assert method.null_gain(np.ones(3), np.zeros(3)) == 0.0
    assert method.null_gain(np.zeros(3), np.ones(3)) == 0.0  # ẋ = 0 gives k = 0


def test_improved_gpm_meets_tolerance_or_fails():
    problem = load_problem("paper-s2")
    trajectory = simulate(problem, make_method("gpm-improved", problem))
    assert hand_end_point_errors_mm(problem, trajectory).max() <= 0.1
    with pytest.raises(MethodFailure, match="above tolerance"):
        simulate(problem, make_method("gpm-improved", problem, tolerance=1e-14, max_iterations=1))


@pytest.mark.parametrize("scene", ["paper-s2", "panda-spheres"])
def test_qp_clear_and_within_limits(scene):
    problem = load_problem(scene)
    trajectory = simulate(problem, make_method("qp", problem, solver="daqp"))
    ev = problem.distances()
    assert min(ev.clearance(q) for q in trajectory.q) > 0.0
    if scene == "paper-s2":
        assert min(hand_dmin_3r(problem, q) for q in trajectory.q) > problem.scene.obstacles[0].radius
    assert all(problem.robot.within_limits(q) for q in trajectory.q)
    speeds = np.abs(np.diff(trajectory.q, axis=0)) / problem.samples.period
    assert np.all(speeds <= problem.robot.v_max + 1e-9)


@pytest.mark.parametrize("scene", ["paper-s2", "panda-spheres"])
def test_qp_same_answer_from_two_solvers(scene):
    problem = load_problem(scene)
    a = simulate(problem, make_method("qp", problem, solver="osqp"))
    b = simulate(problem, make_method("qp", problem, solver="daqp"))
    c = simulate(problem, make_method("qp", problem, solver="quadprog"))
    # a correction with a damper active leaves the task error where only the ε-regularisation decides: the solvers'
    # own tolerances show there (up to 3e-6 rad: OSQP on panda-spheres, quadprog on paper-s2); the fixed sub-steps
    # agree to 1e-6
    np.testing.assert_allclose(a.q, b.q, atol=1e-5)
    np.testing.assert_allclose(c.q, b.q, atol=1e-5)
    fixed = [simulate(problem, make_method("qp", problem, solver=s, substep_rule="fixed"))
             for s in ("osqp", "daqp", "quadprog")]
    np.testing.assert_allclose(fixed[0].q, fixed[1].q, atol=1e-6)
    np.testing.assert_allclose(fixed[2].q, fixed[1].q, atol=1e-6)


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2", "window", "ur5-rail-window"])
def test_the_corrected_qp_tracks_at_least_as_well_as_the_sub_steps_and_keeps_the_damper(scene):
    """The corrected rule against the fixed 10 ms sub-steps, both measured by hand (FK of the 3R / window by
    hand on the paper scenes, Pinocchio on the UR5): the tracking error no larger (here below 1e-6 m), the
    clearance no smaller and within 1 µm of d_s (what at most 3 linearised corrections leave; the fixed sub-steps
    end 12 µm below it on S1), every joint's displacement per sample within v_max · dt."""
    problem = load_problem(scene)
    fixed = simulate(problem, make_method("qp", problem, substep_rule="fixed"))
    corrected = simulate(problem, make_method("qp", problem))
    method = make_method("qp", problem)

    def errors(trajectory):
        if scene.startswith("paper"):
            reached = np.array([fk_3r_joints(q)[-1][:2] for q in trajectory.q])
        elif scene == "window":
            reached = np.array([fk_window_joints(q)[-1][:2] for q in trajectory.q])
        else:
            return np.array([np.linalg.norm(problem.robot.frame_placement(q).translation
                                            - problem.sample_target(problem.samples, k).translation)
                             for k, q in enumerate(trajectory.q)])
        return np.linalg.norm(reached - problem.samples.points[:, :2], axis=1)

    assert np.max(errors(corrected)) <= np.max(errors(fixed))
    assert np.max(errors(corrected)) < 1e-6
    ev = problem.distances()
    clearance = min(ev.clearance(q) for q in corrected.q)
    assert clearance >= min(ev.clearance(q) for q in fixed.q)
    assert clearance >= method.p["d_safety"] - 1e-6
    steps = np.abs(np.diff(corrected.q, axis=0))
    assert np.all(steps <= problem.robot.v_max * np.diff(problem.samples.times)[:, None] + 1e-9)
    assert all(problem.robot.within_limits(q) for q in corrected.q)


def test_parameters_are_validated_at_construction():
    problem = load_problem("paper-s2")
    with pytest.raises(ParameterError, match="unknown parameter 'kk'; valid: k, rule, manifold"):
        make_method("stepwise", problem, kk=1.0)
    with pytest.raises(ParameterError, match=r"'psi' = -2.0 is outside \[-1.0, -0.2\]"):
        make_method("gpm-adaptive", problem, psi=-2.0)
    with pytest.raises(ParameterError, match="'k' must be float"):
        make_method("gpm", problem, k="big")
    with pytest.raises(ParameterError, match="'solver' = 'nosuch' is not installed; available: "):
        make_method("qp", problem, solver="nosuch")


SCENES = ["paper-s1", "paper-s2", "paper-s2-lambda40", "paper-gpm", "paper-timing", "window", "panda-spheres"]


@pytest.mark.parametrize("scene", SCENES)
def test_every_method_passes_the_conformance_kit_on_every_scene_it_can_run(scene):
    problem = load_problem(scene)
    methods, unavailable = discover_methods()
    assert {"stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp"} <= set(methods), unavailable
    for name, cls in sorted(methods.items()):
        if cls.cannot_run(problem):
            continue
        extra = {"solver": "daqp"} if name == "qp" else {}
        try:
            check_method(lambda name=name, extra=extra: make_method(name, problem, **extra), problem)
        except MethodFailure as exc:  # a failure is a result, but not on these scenes
            pytest.fail(f"{name} failed on {scene}: {exc}")


def test_planar_angles_stay_in_the_paper_range():
    problem = load_problem("paper-s2")
    trajectory = simulate(problem, make_method("stepwise", problem))
    assert np.all(np.abs(trajectory.q) <= math.pi)


def test_a_stepwise_step_never_jumps_a_gap_of_the_feasible_set():
    """Planted defect (a θs step checked only by whether G(target, θs) exists): the 3R's end point at (0, 0.1001) m
    has θ1 feasible on [−3.0784, 3.0784] rad (|SW| ≤ l2 + l3, by hand: cos θ1 ≥ (ρ² + l1² − 0.04)/(2 l1 ρ) =
    −0.998) and, 2π on, again; a step from 3.0774 to 3.278 crosses the gap (3.0784, 3.2048) into the next piece,
    where G exists too. The step must end in the piece it started from."""
    problem = load_problem("paper-s1")
    method = make_method("stepwise", problem)
    method.reset(problem, problem.q0.copy())
    target = np.array([0.0, 0.1001])
    edge = math.acos((0.1001**2 + 0.01 - 0.04) / (2 * 0.1 * 0.1001))
    assert edge == pytest.approx(3.0784, abs=1e-4)
    assert method.analytic.configuration(target, np.array([3.278]), method.branch).feasible  # the other piece
    theta, q = method._feasible_theta(target, np.array([3.278]), np.array([3.0774]))
    assert 3.0774 <= theta[0] <= edge and np.linalg.norm(problem.robot.task_value(q, "xy") - target) < 1e-12


def test_the_3r_segment_test_agrees_with_dense_sampling_of_the_manifold():
    """``segment_feasible`` (closed form) against brute force: 2000 random end points near the base and segments
    between two feasible θ1, each sampled at 2001 points through ``configuration`` (a gap narrower than the
    sampling, 4 mrad at most, would be missed by the brute force: this seed draws none). Where the whole circle is
    reachable, the interval's pieces end at α + π (the angle of W plus π, by hand), so a segment across it is
    not within one piece either."""
    problem = load_problem("paper-s1")
    manifold = problem.robot.manifold("xy")
    rng = np.random.default_rng(7)
    checked = gaps = 0
    for _ in range(2000):
        target = rng.uniform(-0.2, 0.2, 2)
        a, b = rng.uniform(-4.0, 4.0, 2)
        feasible = lambda x, w=target: manifold.configuration(w, np.array([x]), 1).feasible  # noqa: E731
        if not (feasible(a) and feasible(b)):
            continue
        grid = np.linspace(min(a, b), max(a, b), 2001)
        inside = np.array([feasible(x) for x in grid])
        cut = math.atan2(target[0], target[1]) + math.pi
        crosses_cut = math.ceil((grid[0] - cut) / (2 * math.pi)) <= math.floor((grid[-1] - cut) / (2 * math.pi))
        checked += 1
        gaps += not inside.all()
        assert manifold.segment_feasible(target, a, b) == bool(inside.all() and not crosses_cut), (target, a, b)
    assert checked > 300 and gaps > 30
