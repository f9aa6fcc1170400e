"""The closed-form manifold tangents against finite differences and Pinocchio's Jacobian; the QP
IK's defaults keep clear on every built-in scene, its damper holds at every sub-step, and ξ acts."""

import numpy as np
import pytest

import redbench
from redbench.methods import qp_ik
from redbench.problem.scene import scene_names
from redbench.robots import load_robot

WRAP = lambda x: np.angle(np.exp(1j * x))  # noqa: E731


@pytest.mark.parametrize("name", ["planar3r", "window-manipulator"])
def test_closed_form_tangent_against_finite_differences_and_the_jacobian(name):
    robot = load_robot(name)
    manifold = robot.manifold("xy")
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(500):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        tangent = manifold.tangent(q)
        W, branch = robot.task_point(q), manifold.branch_of(q)
        here = manifold.configuration(W, q[:1], branch)
        if tangent is None or not here.feasible or np.abs(WRAP(here.q - q)).max() > 1e-9:
            continue
        J = robot.task_jacobian(q, "xy")
        if abs(np.linalg.det(J[:, 1:])) < 1e-2 * np.abs(J).max() ** 2:  # keep away from singular arms
            continue
        h = 1e-6
        up, down = (manifold.configuration(W, q[:1] + s * h, branch) for s in (1, -1))
        if not (up.feasible and down.feasible):
            continue
        fd = WRAP(up.q - down.q) / (2 * h)
        np.testing.assert_allclose(tangent, fd, rtol=1e-5, atol=1e-6)
        by_jacobian = -np.linalg.solve(J[:, 1:], J[:, :1]).ravel()  # Pinocchio: J_o dq_o = −J_s
        np.testing.assert_allclose(tangent[1:], by_jacobian, rtol=1e-9, atol=1e-9)
        assert tangent[0] == 1.0
        checked += 1
    assert checked > 200


def test_tangent_is_none_at_a_stretched_elbow():
    manifold = load_robot("planar3r").manifold("xy")
    assert manifold.tangent(np.array([0.3, 0.2, 0.0])) is None


@pytest.mark.parametrize("scene", scene_names())
def test_qp_defaults_keep_clear_on_every_built_in_scene(scene):
    problem = redbench.load_problem(scene)
    method = qp_ik.QPIK(**problem.method_defaults("qp"))
    trajectory = redbench.simulate(problem, method)
    evaluator = problem.distances()
    clearance = min(evaluator.raw_distances(q).min() for q in trajectory.q)  # coal, by the test
    assert clearance > 0, f"{scene}: min clearance {clearance:.3g} m"


def test_qp_damper_holds_at_every_sub_step_and_xi_acts(monkeypatch):
    """Every QP the fixed rule solves (daqp, called directly) keeps each near pair's damper row, and a slower
    damper (ξ) keeps the link farther away under both rules."""
    problem = redbench.load_problem("paper-s1")
    fixed = {**problem.method_defaults("qp"), "substep_rule": "fixed"}
    solves = []
    original = qp_ik.daqp_solve

    def recording(P, c, G, h, lb, ub, warm):
        x = original(P, c, G, h, lb, ub, warm)
        solves.append((G, h, x))
        return x

    monkeypatch.setattr(qp_ik, "daqp_solve", recording)
    redbench.simulate(problem, qp_ik.QPIK(**fixed))
    assert len(solves) == 10 * 10  # 10 samples of 100 ms, each in 10 sub-steps of 10 ms
    active = 0
    for G, h, v in solves:
        if G is None:
            continue
        active += len(h)
        assert np.all(G @ v <= h + 1e-9)  # (∂d/∂q) v ≥ −ξ (d − d_s)/(d_i − d_s)
    assert active > 0  # the damper was exercised
    monkeypatch.setattr(qp_ik, "daqp_solve", original)
    evaluator = problem.distances()
    for params in (fixed, problem.method_defaults("qp")):
        gentle, eager = (min(evaluator.raw_distances(q).min() for q in redbench.simulate(
            problem, qp_ik.QPIK(**{**params, "xi": xi})).q) for xi in (0.02, 0.5))
        assert gentle > eager > 0  # a slower damper keeps the link farther away


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2", "paper-s2-lambda40", "window", "paper-timing"])
def test_stepwise_closed_form_and_jacobian_tangents_give_the_same_trajectory(scene):
    """The same trajectory either way, also where H_v is stationary along the manifold (the window
    at step 5, dH/dd2 = ±8e-16 by rounding): a rounding-level derivative makes no step."""
    from redbench.methods.stepwise import StepwiseSelfMotion

    class ByJacobian(StepwiseSelfMotion):
        def reset(self, problem, q0):
            super().reset(problem, q0)
            self.closed_form_tangent = None

    problem = redbench.load_problem(scene)
    params = problem.method_defaults("stepwise")
    closed = redbench.simulate(problem, StepwiseSelfMotion(**params))
    jacobian = redbench.simulate(problem, ByJacobian(**params))
    np.testing.assert_allclose(closed.q, jacobian.q, rtol=0, atol=1e-12)


def _qp_at_start(rule: str = "corrected"):
    import redbench
    from redbench.method.registry import make_method

    problem = redbench.load_problem("paper-s1")
    method = make_method("qp", problem, substep_rule=rule)
    method.reset(problem.private_copy(), problem.q0.copy())
    return problem, method


def test_the_corrected_rule_keeps_each_joints_displacement_per_sample_within_v_max_dt():
    """A 100 ms sample towards a target 30 mm away with every speed limit cut to 0.05 rad/s: the first QP
    saturates at the limit and the corrections (the task error is still large) may not add to it: each joint
    moves at most v_max·dt over the sample, corrections included (bounds that forgot the displacement already
    moved would let a correction add another v_max·dt)."""
    for direction in ([1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]):  # each joint pushed both ways
        problem, method = _qp_at_start()
        method.v_max = np.full(problem.robot.nq, 0.05)
        dt = 0.1
        start = method.q.copy()
        q = method.step(method.previous_target + 0.03 * np.array(direction), dt, dt)
        assert method.fallbacks == 0  # the corrections ran (no fallback to the fixed sub-steps)
        assert np.all(np.abs(q - start) <= method.v_max * dt + 1e-12), direction
        assert np.max(np.abs(q - start)) == pytest.approx(0.05 * dt, rel=1e-6)  # the bound binds


def test_a_sample_no_longer_than_the_substep_is_one_qp():
    problem, method = _qp_at_start()
    calls = []
    solve = method._solve
    method._solve = lambda *a, **k: calls.append(1) or solve(*a, **k)
    target = problem.target(problem.samples.points[1])
    method.step(target, 0.01, 0.01)  # dt = substep: one QP, no correction
    assert len(calls) == 1
    calls.clear()
    method.step(target, 0.015, 0.005)  # shorter still
    assert len(calls) == 1
