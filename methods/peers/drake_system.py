"""Drake's collision-aware differential IK: ``DifferentialInverseKinematicsSystem`` with its CollisionConstraint.

Drake 1.51's header for ``DoDifferentialInverseKinematics`` (the ``drake-diffik`` peer, which has no
obstacles) points to this system. At every 10 ms sub-step it solves, for the commanded velocity v,

``min_v  G ‖Jv_TG v − Vd_TG‖² + ‖P (v − K (q_nominal − q))‖²``  (LeastSquaresCost, JointCenteringCost)

subject to its JointVelocityLimitConstraint (the URDF's velocity limits, scaled to zero within
``min_margin`` of a position limit) and its CollisionConstraint (``φ + φ̇ Δt ≥ φ_s`` for every robot–obstacle
pair within the influence distance, from the ``SceneGraphCollisionChecker``'s distances), with
``Vd_TG = K_VX (X_TG_desired ⊖ X_TG) / Δt``; then ``q ← q + v Δt``. G weights the Cartesian error against
the posture term, P the null-space projector of the tracked axes, K the posture gain.

The weights follow one rule on every scene: ``G = 1e4`` (Drake's default 1 lets the posture term pull the arm
12.9 mm off S1's path; 1e4 makes tracking dominate), every other setting Drake's default (posture gain 1
towards q0, joint margins 2.5 mm / 0.1, ``K_VX = 1``), the safety and influence distances the QP IK's
(d_s = 0.2 mm, d_i = 20 mm), no Cartesian velocity clamp. Robot–robot pairs are filtered out, as in the
suite's distance model. The distances it constrains are Drake's (FCL); the harness measures with coal.
What it cannot express: the paper's H_v criterion, exact tracking.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, MethodFailure, Param, Requirements
from redbench.methods.failures import DrakeLogWatch, LibraryFailures
from redbench.methods.peers import PEERS_HINT
from redbench.methods.peers.drake_plant import _add_kinematic_urdf, _position_index, register_scene_geometry
from redbench.methods.peers.substeps import SubSteppedPeer, task_position

QP_FAILED = "QP failed to solve"  # the system's log line when its QP fails and it returns zero velocity


@contextmanager
def _quiet_stdout():
    """File descriptor 1 sent to /dev/null: the QP solver inside the system prints a line per solve
    ("Polishing not needed …") that no option of the system turns off."""
    saved = os.dup(1)
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


class DrakeDiffIKSystem(SubSteppedPeer):
    name = "drake-diffik-collision"
    summary = ("Drake's DifferentialInverseKinematicsSystem: least-squares Cartesian cost, joint centering, joint "
               "velocity limits and its collision constraint against the scene's obstacles (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT,
                            urdf=True)
    departures = (
        "cartesian_qp_weight 1e4 (Drake's default 1): at 1 the posture term pulls S1's end point 12.9 mm off the "
        "path; the same weight on every scene",
        "safety and influence distances 0.2 mm and 20 mm (Drake's defaults 0 and unbounded): the QP IK's d_s and "
        "d_i; the peers and spatial matrices also run the system at Drake's defaults (weight 1, distances 0 and "
        "unbounded), beside",
        "10 ms clock (Drake's time_step is the user's): the QP IK's sub-step, towards interpolated targets",
        "robot-robot pairs filtered out of the collision checker: the suite measures robot-obstacle pairs only; "
        "shapes fixed to the world (a base) left out, as drake-ik's filter leaves them out of its pairs",
        "no Cartesian velocity clamp (Vd_TG_limit has no default in Drake; the pose error over one 10 ms step is "
        "asked for in full, as of pink's and mink's frame tasks at gain 1)",
        "a sub-step whose QP fails returns zero velocity (Drake's behaviour, kept): counted as library_failures "
        "beside the metrics, and a cell that holds still while the target moves is flagged stalled",
    )
    params = (
        Param("cartesian_weight", float, 1e4, "", "G: the least-squares Cartesian cost's weight", low=0.0),
        Param("posture_gain", float, 1.0, "1/s", "K: the joint-centering gain towards q0 (Drake's default)", low=0.0),
        Param("d_safety", float, 2e-4, "m", "the collision constraint's safety distance (the QP IK's d_s)", low=0.0),
        Param("d_influence", float, 0.02, "m", "pairs beyond this are ignored (the QP IK's d_i)", low=0.0),
        Param("substep", float, 0.01, "s", "the system's clock Δt: a longer sample is split into sub-steps",
              low=1e-5),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        from pydrake.common import Parallelism
        from pydrake.common.value import AbstractValue
        from pydrake.math import RigidTransform
        from pydrake.multibody.inverse_kinematics import DifferentialInverseKinematicsSystem as System
        from pydrake.multibody.math import SpatialVelocity
        from pydrake.planning import DofMask, JointLimits, RobotDiagramBuilder, SceneGraphCollisionChecker
        from pydrake.systems.framework import BusValue

        robot, p = problem.robot, self.p
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        _add_kinematic_urdf(plant, robot)
        register_scene_geometry(plant, problem)
        plant.Finalize()
        frame = plant.GetFrameByName(robot.task_frame)
        instance = frame.body().model_instance()
        checker = SceneGraphCollisionChecker(model=builder.Build(), robot_model_instances=[instance],
                                             edge_step_size=0.05, env_collision_padding=0.0,
                                             self_collision_padding=0.0,
                                             implicit_context_parallelism=Parallelism(1))  # one thread, as the others
        bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
        for i, a in enumerate(bodies):  # robot-obstacle pairs only, as the suite's distance model
            for b in bodies[i + 1:]:
                checker.SetCollisionFilteredBetween(a, b, True)
        n = plant.num_positions()
        self.index = _position_index(plant, robot)
        goal = str(frame.scoped_name())
        mask = np.array({"xy": [0, 0, 0, 1, 1, 0], "xyz": [0, 0, 0, 1, 1, 1], "pose": [1] * 6}[problem.task_space],
                        float)
        recipe = System.Recipe()
        cost = System.LeastSquaresCost.Config()
        cost.cartesian_qp_weight, cost.cartesian_axis_masks = p["cartesian_weight"], {goal: mask}
        recipe.AddIngredient(System.LeastSquaresCost(cost))
        centering = System.JointCenteringCost.Config()
        centering.posture_gain, centering.cartesian_axis_masks = p["posture_gain"], {goal: mask}
        recipe.AddIngredient(System.JointCenteringCost(centering))
        collision = System.CollisionConstraint.Config()
        collision.safety_distance, collision.influence_distance = p["d_safety"], p["d_influence"]
        recipe.AddIngredient(System.CollisionConstraint(collision))
        lower, upper, v_max = np.full(n, -np.inf), np.full(n, np.inf), np.full(n, np.inf)
        lower[self.index], upper[self.index], v_max[self.index] = robot.q_lower, robot.q_upper, robot.v_max
        limits = JointLimits(lower, upper, -v_max, v_max, np.full(n, -np.inf), np.full(n, np.inf))
        recipe.AddIngredient(System.JointVelocityLimitConstraint(System.JointVelocityLimitConstraint.Config(),
                                                                 limits))
        unclamped = SpatialVelocity(np.full(3, 1e6), np.full(3, 1e6))
        self.positions = np.zeros(n)
        self.positions[self.index] = q0
        nominal = self.positions.copy()

        def clocked(time_step: float):
            """The system and its context at clock ``time_step`` (s): Δt relates the pose error to the velocity,
            so it must be the sub-step the velocity is integrated over."""
            system = System(recipe, str(plant.world_frame().scoped_name()), checker, DofMask(n, True), time_step,
                            1.0, unclamped)
            context = system.CreateDefaultContext()
            system.get_input_port_nominal_posture().FixValue(context, nominal)
            return system, context

        self.clocked, self.systems = clocked, {}
        plant_context = plant.CreateDefaultContext()
        plant.SetPositions(plant_context, self.positions)
        self.start = plant.CalcRelativeTransform(plant_context, plant.world_frame(), frame)
        self.goal, self.problem = goal, problem
        self.make_pose, self.make_bus, self.make_value = RigidTransform, BusValue, AbstractValue.Make
        self.previous = problem.target(problem.path.start)
        self.failures, self.watch = LibraryFailures(), DrakeLogWatch(QP_FAILED)

    def diagnostics(self) -> dict[str, float]:
        """The sub-steps at which the system's QP failed and it returned zero velocity (its documented
        behaviour): ``library_failures`` and the time of the first."""
        return self.failures.diagnostics()

    def current(self) -> np.ndarray:
        return self.positions[self.index].copy()

    def sub_step(self, goal, t: float, dt: float) -> None:
        """One evaluation of the system's commanded velocity towards ``goal``, integrated over ``dt`` (s)."""
        if isinstance(goal, pin.SE3):
            pose = self.make_pose(goal.homogeneous)
        else:
            pose = self.make_pose(self.start.rotation(), task_position(self.start.translation(), goal))
        bus = self.make_bus()
        bus.Set(self.goal, self.make_value(pose))
        if dt not in self.systems:  # one per sub-step length (a scene's samples are evenly spaced: usually one)
            self.systems[dt] = self.clocked(dt)
        system, context = self.systems[dt]
        system.get_input_port_desired_cartesian_poses().FixValue(context, bus)
        system.get_input_port_position().FixValue(context, self.positions)
        try:
            with _quiet_stdout(), self.watch:
                velocity = np.asarray(system.get_output_port_commanded_velocity().Eval(context))
        except RuntimeError as exc:
            raise MethodFailure(f"Drake DifferentialInverseKinematicsSystem: {exc} at t = {t:.4g} s") from None
        if not np.all(np.isfinite(velocity)):
            raise MethodFailure(f"Drake DifferentialInverseKinematicsSystem: no velocity at t = {t:.4g} s")
        for words in self.watch.take():
            self.failures.record(t, words.split(";")[0])
        self.positions = self.positions + velocity * dt
