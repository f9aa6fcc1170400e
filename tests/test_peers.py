"""The pink peer: against a hand-built QP of the same tasks, through the conformance kit and
`redbench run`, and listed as unavailable with the install hint where pink is missing."""

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import redbench
from redbench.method.registry import make_method

pytest.importorskip("pink")  # the peers extra: installed by scripts/setup-env


def hand_built_position_step(problem, target) -> np.ndarray:
    """The least-squares step of a position frame task (cost 1, orientation 0, gain 1) and a posture task (cost
    1e-3) at q0, limits inactive, by Pinocchio: Δq = −H⁻¹c, H = (WJ)ᵀWJ + w_p²I + μI, c = (We)ᵀWJ,
    e = log6(T_b⁻¹T_t), J = −Jlog6(T_t⁻¹T_b) J_b, W = diag(1, 1, 1, 0, 0, 0), μ = 1e-12."""
    robot = problem.robot
    model, data, q0 = robot.model, robot.model.createData(), problem.q0
    pin.framesForwardKinematics(model, data, q0)
    T_b = data.oMf[robot.task_frame_id]
    T_t = pin.SE3(T_b.rotation, np.asarray(target))
    e = pin.log6(T_b.actInv(T_t)).vector
    J = -pin.Jlog6(T_t.actInv(T_b)) @ pin.computeFrameJacobian(model, data, q0, robot.task_frame_id, pin.LOCAL)
    W = np.diag([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    WJ = W @ J
    return -np.linalg.solve(WJ.T @ WJ + (1e-3**2 + 1e-12) * np.eye(robot.nq), (W @ e) @ WJ)


def test_one_pink_step_equals_a_hand_built_qp_of_the_same_tasks():
    """Position frame task (cost 1, orientation 0, gain 1) and posture task (cost 1e-3) at q0 on the
    Panda, no barrier, limits inactive: Δq = −H⁻¹c with H = (WJ)ᵀWJ + w_p²I + μI, c = (We)ᵀWJ,
    e = log6(T_b⁻¹T_t), J = −Jlog6(T_t⁻¹T_b) J_b (Pinocchio only)."""
    problem = redbench.load_problem("panda-spheres")
    method = make_method("pink", problem, barriers=False, substep=1.0)
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    target, dt = problem.target(samples.points[1]), float(samples.times[1] - samples.times[0])
    q_pink = method.step(target, float(samples.times[1]), dt)

    q0 = problem.q0
    dq = hand_built_position_step(problem, target)
    np.testing.assert_allclose(q_pink - q0, dq, atol=1e-6)
    assert np.linalg.norm(problem.robot.task_point(q_pink) - target) < 1e-4  # one step reaches the sample


@pytest.mark.parametrize("scene", ["paper-s2", "panda-spheres"])
def test_pink_passes_the_conformance_kit(scene):
    problem = redbench.load_problem(scene)
    trajectory = redbench.check_method(lambda: make_method("pink", problem), problem, tracking_tolerance=1e-3)
    evaluator = problem.distances()
    assert min(evaluator.raw_distances(q).min() for q in trajectory.q) > 0  # the barrier keeps it clear


def test_pink_through_redbench_run(tmp_path):
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "peers"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s1", "panda-spheres"]\n'
                      'methods = ["pink", "qp"]\n')
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "run", str(matrix), "--out", str(tmp_path / "o"),
                           "--strict"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "pink" in proc.stdout
    # the report says where pink's set-up departs from pink's defaults, and the built-in QP IK has no such row
    from redbench.reporting.report import build_report

    build_report(tmp_path / "o")
    text = (tmp_path / "o" / "report.md").read_text()
    section = text.split("Peers' set-up: where it departs", 1)[1].split("\n\n", 2)[1]
    assert "| pink | SelfCollisionBarrier safe_displacement_gain 0 (pink's default 1.0)" in section
    assert "| qp |" not in section


def test_without_pink_the_method_says_how_to_get_it(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "pink" else real(name, *a))
    problem = redbench.load_problem("paper-s2")
    reason = make_method("pink", problem).cannot_run(problem)
    assert reason == "needs the optional dependency 'pink' (install the peers extra: pip install 'redbench[peers]')"


def test_without_mujoco_mink_says_how_to_get_it(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mujoco" else real(name, *a))
    problem = redbench.load_problem("paper-s2")
    reason = make_method("mink", problem).cannot_run(problem)
    assert reason == "needs the optional dependency 'mujoco' (install the peers extra: pip install 'redbench[peers]')"


def test_one_drake_diffik_step_is_the_least_norm_velocity_by_pinocchio():
    """No limit active and no centering: DiffIK's v minimises ‖v‖ subject to J v = V with
    V = (p_desired − p)/dt, so v = J⁺V with Pinocchio's translational Jacobian."""
    pytest.importorskip("pydrake")
    problem = redbench.load_problem("panda-spheres")
    method = make_method("drake-diffik", problem, substep=1.0)  # one solve per sample
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    target, dt = problem.target(samples.points[1]), float(samples.times[1] - samples.times[0])
    q_drake = method.step(target, float(samples.times[1]), dt)
    robot = problem.robot
    J = robot.task_jacobian(problem.q0, "xyz")
    V = (np.asarray(target) - robot.task_point(problem.q0)) / dt
    v = J.T @ np.linalg.solve(J @ J.T, V)
    np.testing.assert_allclose((q_drake - problem.q0) / dt, v, atol=1e-6)


@pytest.mark.parametrize("scene", ["paper-s2", "panda-spheres", "window"])
def test_drake_diffik_tracks_and_passes_the_conformance_kit(scene):
    pytest.importorskip("pydrake")
    problem = redbench.load_problem(scene)
    redbench.check_method(lambda: make_method("drake-diffik", problem), problem, tracking_tolerance=1e-3)


@pytest.mark.parametrize("scene", ["paper-s1", "panda-spheres"])
def test_drake_ik_meets_its_constraints_by_pinocchio_fk_and_coal(scene):
    """At every sample: the end point within the position box (Pinocchio FK) and every
    robot-obstacle pair at least min_distance apart (coal; Drake sees a planar link as a 1 µm capsule)."""
    pytest.importorskip("pydrake")
    problem = redbench.load_problem(scene)
    method = make_method("drake-ik", problem)
    trajectory = redbench.simulate(problem, method)
    evaluator = problem.distances()
    for q, point in zip(trajectory.q[1:], trajectory.samples.points[1:]):
        reached = problem.robot.task_point(q)[: len(problem.target(point))]
        slack = 1e-6  # SNOPT's feasibility tolerance
        assert np.abs(reached - problem.target(point)).max() <= method.p["tolerance"] + slack
        assert evaluator.raw_distances(q).min() >= method.p["min_distance"] - 2e-6


def test_drake_ik_with_ipopt_and_the_conformance_kit():
    pytest.importorskip("pydrake")
    problem = redbench.load_problem("paper-s2")
    redbench.check_method(lambda: make_method("drake-ik", problem, solver="ipopt"), problem,
                          tracking_tolerance=1e-6)


def test_pink_with_its_closest_pairs_holds_fewer_rows_and_moves_the_same():
    """pink's n_collision_pairs = N keeps the N closest pairs: on the Panda (38 pairs) N = 4 gives the same
    trajectory as every pair (the far ones never bind), with a 4-row barrier."""
    problem = redbench.load_problem("panda-spheres")
    every = redbench.simulate(problem, make_method("pink", problem))
    method = make_method("pink", problem, closest_pairs=4)
    closest = redbench.simulate(problem, method)
    assert method.barriers[0].dim == 4 and len(problem.distance_model.pair_offsets) == 38
    np.testing.assert_array_equal(closest.q, every.q)


def test_drake_diffik_sub_steps_like_the_qp_ik():
    """paper-s1's 100 ms samples: at 10 ms sub-steps (the default) the first sub-step is Drake's least-norm
    velocity towards the interpolated target (J⁺V by Pinocchio over 10 ms), and the end-point error falls more
    than tenfold against one solve per sample."""
    pytest.importorskip("pydrake")
    from redbench.method.toolkit import interpolate_target

    problem = redbench.load_problem("paper-s1")
    method = make_method("drake-diffik", problem)
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    first = interpolate_target(problem, problem.target(problem.path.start), problem.target(samples.points[1]), 0.1)
    method.sub_step(first, 0.01, 0.01)
    robot = problem.robot
    J = robot.task_jacobian(problem.q0, "xy")
    v = J.T @ np.linalg.solve(J @ J.T, (first - robot.task_value(problem.q0, "xy")) / 0.01)
    np.testing.assert_allclose((method.positions[method.index] - problem.q0) / 0.01, v, atol=1e-6)

    def worst(**params):
        q = redbench.simulate(problem, make_method("drake-diffik", problem, **params)).q
        return max(np.linalg.norm(robot.task_value(qk, "xy") - problem.target(p)) for qk, p in zip(q, samples.points))

    assert worst() < worst(substep=1.0) / 10


def test_drake_ik_one_program_per_run_equals_a_program_per_sample():
    """The run's one program, its bounds and cost updated, against Drake's IK built afresh at every sample (the
    shape of Drake's examples), on the first samples of paper-s1."""
    pytest.importorskip("pydrake")
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import SnoptSolver

    problem = redbench.load_problem("paper-s1")
    method = make_method("drake-ik", problem)
    method.reset(problem, problem.q0.copy())
    fresh = np.array(method.positions)
    samples = problem.samples
    for k in range(1, 11):
        t, dt = float(samples.times[k]), float(samples.times[k] - samples.times[k - 1])
        ours = method.step(problem.target(samples.points[k]), t, dt)
        plant, context = method.plant, method.plant_context
        plant.SetPositions(context, fresh)
        ik = InverseKinematics(plant, context)
        position = np.append(problem.target(samples.points[k]), 0.0)
        tol = method.p["tolerance"]
        ik.AddPositionConstraint(method.frame, np.zeros(3), plant.world_frame(),
                                 np.array([position[0] - tol, position[1] - tol, -np.inf]),
                                 np.array([position[0] + tol, position[1] + tol, np.inf]))
        ik.AddMinimumDistanceLowerBoundConstraint(method.p["min_distance"], method.p["influence"])
        prog = ik.get_mutable_prog()
        prog.AddQuadraticErrorCost(np.eye(len(fresh)), fresh, ik.q())
        result = SnoptSolver().Solve(prog, fresh, None)
        assert result.is_success()
        fresh = result.GetSolution(ik.q())
        np.testing.assert_allclose(ours, fresh[method.index], atol=1e-9)


def test_drake_collision_aware_diffik_is_the_least_norm_velocity_away_from_obstacles():
    """Drake's DifferentialInverseKinematicsSystem on the Panda's full pose (6 rows, 7 joints), no posture gain,
    no pair within d_i: the commanded velocity meets the Cartesian velocity and then minimises the null-space
    part, so one 10 ms sub-step from q0 is v = J⁺V with Pinocchio's Jacobian, V = [p_goal − p; log3(R_goal Rᵀ)]/Δt.
    (Not so on a 3-row task, where Drake's centering projector leaves part of the null space free.)"""
    pytest.importorskip("pydrake")
    from redbench.method.toolkit import interpolate_target, task_difference

    problem = redbench.load_problem("panda-pose")
    method = make_method("drake-diffik-collision", problem, posture_gain=0.0)
    method.reset(problem, problem.q0.copy())
    assert problem.distances().raw_distances(problem.q0).min() > method.p["d_influence"]
    samples = problem.samples
    dt = float(samples.times[1] - samples.times[0])
    n = math.ceil(dt / 0.01 - 1e-9)
    goal = interpolate_target(problem, problem.target(problem.path.start), problem.sample_target(samples, 1), 1 / n)
    method.sub_step(goal, dt / n, dt / n)
    robot = problem.robot
    J = robot.task_jacobian(problem.q0, "pose")
    V = task_difference(problem, robot.task_value(problem.q0, "pose"), goal) / (dt / n)
    v = J.T @ np.linalg.solve(J @ J.T, V)
    # to 2 % of the largest joint speed: the system solves with OSQP at its default tolerances (ADMM, unpolished)
    np.testing.assert_allclose((method.positions[method.index] - problem.q0) / (dt / n), v, atol=2e-2 * np.abs(v).max())


@pytest.mark.parametrize("scene", ["paper-s1", "ur5-rail-window"])
def test_drake_collision_aware_diffik_keeps_clear_by_coal(scene):
    """Its collision constraint holds every robot-obstacle pair near d_s = 0.2 mm (coal's distances: a
    linearised constraint may end a few µm inside), where the obstacle-free DiffIK collides; and it passes the
    conformance kit."""
    pytest.importorskip("pydrake")
    problem = redbench.load_problem(scene)
    trajectory = redbench.simulate(problem, make_method("drake-diffik-collision", problem))
    evaluator = problem.distances()
    assert min(evaluator.raw_distances(q).min() for q in trajectory.q) >= 2e-4 - 1e-5
    free = redbench.simulate(problem, make_method("drake-diffik", problem))
    assert min(evaluator.raw_distances(q).min() for q in free.q) < 0.0
    redbench.check_method(lambda: make_method("drake-diffik-collision", problem), problem, tracking_tolerance=1e-3)


@pytest.mark.parametrize("scene", ["paper-s1", "window", "panda-spheres", "ur5-rail-window"])
def test_the_mjcf_mink_runs_on_has_pinocchios_kinematics_and_geometry(scene):
    """The MJCF written for mink, against Pinocchio: the task site and every robot geom placed alike (to 1e-12 m
    and rad) at 20 random configurations, the obstacles where the scene puts them, and the same shape sizes."""
    mujoco = pytest.importorskip("mujoco")
    from redbench.methods.peers.mjcf import mjcf_of

    problem = redbench.load_problem(scene)
    text, robot_geoms, obstacles = mjcf_of(problem)
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    robot = problem.robot
    pin_data, geometry_data = robot.model.createData(), pin.GeometryData(robot.collision_model)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(data.site_xpos[model.site("task").id], robot.task_point(q), atol=1e-12)
        pin.updateGeometryPlacements(robot.model, pin_data, robot.collision_model, geometry_data, q)
        for name, placement in zip(robot_geoms, geometry_data.oMg):
            g = model.geom(name).id
            np.testing.assert_allclose(data.geom_xpos[g], placement.translation, atol=1e-12)
            np.testing.assert_allclose(data.geom_xmat[g].reshape(3, 3), placement.rotation, atol=1e-12)
    scene_obstacles = [g for g in problem.geometry_model.geometryObjects if g.name.startswith("obstacle:")]
    assert len(obstacles) == len(scene_obstacles)
    for name, g in zip(obstacles, scene_obstacles):
        np.testing.assert_allclose(data.geom_xpos[model.geom(name).id], g.placement.translation, atol=1e-12)
        if hasattr(g.geometry, "radius"):  # MuJoCo needs a radius: a point obstacle is a 1 µm sphere
            assert model.geom_size[model.geom(name).id][0] == pytest.approx(max(g.geometry.radius, 1e-6))


def test_one_mink_step_equals_a_hand_built_qp_of_the_same_tasks():
    """mink's frame task (position cost 1, orientation 0) and posture task (1e-3) at q0 on the Panda, collision
    limit off, limits inactive: the same least squares as pink's, built with Pinocchio:
    Δq = −H⁻¹c, H = (WJ)ᵀWJ + w_p²I + μI, c = (We)ᵀWJ, e = log6(T_b⁻¹T_t), J = −Jlog6(T_t⁻¹T_b) J_b.
    mink's own jlog differs from Pinocchio's Jlog6 in proportion to the error (Δq 0.8 % apart at a 4 mm error), so
    the target is 40 µm away, where Δq agree to 1e-4 and the QP's structure (costs, posture, damping) is tested."""
    pytest.importorskip("mink")
    from redbench.method.toolkit import interpolate_target

    problem = redbench.load_problem("panda-spheres")
    method = make_method("mink", problem, collisions=False, substep=1.0)
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    dt = float(samples.times[1] - samples.times[0])
    target = interpolate_target(problem, problem.target(problem.path.start), problem.target(samples.points[1]), 0.01)
    q_mink = method.step(target, float(samples.times[1]), dt)
    q0 = problem.q0
    dq = hand_built_position_step(problem, target)
    np.testing.assert_allclose(q_mink - q0, dq, rtol=0, atol=2e-4 * np.abs(dq).max())


def test_mink_keeps_clear_where_it_can_and_passes_the_conformance_kit():
    """On S1 mink's collision limit keeps coal's clearance positive at every sample (mink's own distances are
    MuJoCo's); the conformance kit's checks hold on S2."""
    pytest.importorskip("mink")
    problem = redbench.load_problem("paper-s1")
    trajectory = redbench.simulate(problem, make_method("mink", problem))
    evaluator = problem.distances()
    assert min(evaluator.raw_distances(q).min() for q in trajectory.q) > 0.0
    s2 = redbench.load_problem("paper-s2")
    redbench.check_method(lambda: make_method("mink", s2), s2, tracking_tolerance=1e-3)


def test_drake_system_on_the_xarm_solves_its_first_qp_and_moves():
    """The xArm's URDF has a world link: its base capsule, fixed to the world, is left out of Drake's geometry
    (it was an obstacle to link 1, −57 mm at q0, and every QP was infeasible). The first sub-step's QP is solved
    (no failure logged) and the arm moves towards the first target."""
    pytest.importorskip("pydrake")
    problem = redbench.load_problem("xarm7-reach")
    method = make_method("drake-diffik-collision", problem)
    method.reset(problem, problem.q0.copy())
    samples = problem.samples
    q = method.step(problem.sample_target(samples, 1), float(samples.times[1]), float(samples.times[1]))
    assert method.diagnostics()["library_failures"] == 0
    assert np.abs(q - problem.q0).max() > 1e-4


def test_drake_system_counts_its_failed_qps_and_the_harness_marks_the_stall():
    """The xArm scene with its obstacles shifted so that sphere 1 (50 mm radius) is centred on the TCP at q0 (a
    scene file may not start in collision: ``Problem.perturbed`` moves the obstacles unchecked): no velocity
    within the joint limits leaves it in one 10 ms step, so the system's QP fails and it returns zero velocity
    (Drake's documented behaviour) at every sub-step. The method counts each failure (library_failures, the time
    of the first) and holds still; the harness flags the cell stalled from the joint series alone."""
    pytest.importorskip("pydrake")
    from redbench.running.cell import harness_series
    from redbench.running.metrics import compute_metrics

    problem = redbench.load_problem("xarm7-reach")
    tcp = problem.robot.task_value(problem.q0, "xyz")
    problem = problem.perturbed(problem.q0, tcp - np.array([0.30, 0.22, 0.45]))
    assert problem.distances().raw_distances(problem.q0).min() < -0.04
    method = make_method("drake-diffik-collision", problem)
    trajectory = redbench.simulate(problem, method)
    reported = method.diagnostics()
    assert reported["library_failures"] == 200 and reported["first_library_failure_s"] == pytest.approx(0.01)
    m = compute_metrics(harness_series(problem, trajectory, trajectory.step_seconds), problem.robot.prismatic)
    assert m["stalled"] == 1 and m["longest_stall_samples"] == 100


def test_minks_collision_bound_scales_with_one_over_dt():
    """scripts/mink-collision-bound.py, the reproduction in docs/methods.md: mink 1.3.0 bounds a step's normal
    displacement by gain·(d − d_min)/dt, against gain·(d − d_min) = 0.85 × 35 mm = 29.75 mm by hand. At dt = 1 s
    the two agree and the sphere stops 10.25 mm from the plane; at 10 ms the bound is 100 times larger and one
    step (the velocity limit's 100 mm) passes through the plane. If mink changes this, the finding of docs/methods.md
    and the peers' departures are to be revisited."""
    pytest.importorskip("mink")
    import runpy

    one_step = runpy.run_path(str(Path(__file__).parents[1] / "scripts" / "mink-collision-bound.py"))["one_step"]
    bound, documented, step, after = one_step(1.0)
    assert documented == pytest.approx(0.85 * 0.035, abs=1e-9)
    assert bound == pytest.approx(documented, abs=1e-9) and step == pytest.approx(documented, abs=1e-6)
    assert after == pytest.approx(0.040 - documented, abs=1e-6)
    bound, documented, step, after = one_step(0.01)
    assert bound == pytest.approx(documented / 0.01, rel=1e-9)
    assert step == pytest.approx(0.1, abs=1e-6) and after < 0.0
