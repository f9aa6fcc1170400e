"""Peers: the methods users would pick instead, through the same harness (optional dependencies).

``pink`` (pin-pink, the ``peers`` extra): pink's QP differential IK. Per sample, with ``Δq = v dt``:

``min_Δq ½‖W_f (J_f Δq + α_f e_f)‖² + ½‖w_p (Δq + α_p e_p)‖² + ½ μ ‖Δq‖²``

subject to pink's configuration and velocity limits and, with ``barriers``, its
``SelfCollisionBarrier`` (a control barrier function on the distances of the collision pairs of the
geometry model it is handed: here the scene's robot–obstacle pairs). ``e_f = log6(T_b⁻¹ T_t)`` is the
frame task's body-twist error to the target pose (position of the path sample; orientation held at
q0's for the position tasks, with orientation cost 0), ``J_f = −Jlog6(T_t⁻¹ T_b) J_b``, ``W_f`` the
position cost (``[1, 1, 0]`` for a planar ``xy`` task: z is free) and the orientation cost;
``e_p = q − q0``. With ``closest_pairs = N`` the barrier holds the N closest pairs at each solve (pink's
``n_collision_pairs``, documented for exactly this): pink computes each pair's Jacobian row in Python, so
its cost grows with the pairs it holds, while pairs far away never bind. What pink cannot express: the
paper's H_v criterion (the barrier keeps distances above d_min, it does not optimise them), and exact
tracking.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, Method, MethodFailure, Param, Requirements, interpolate_target

PEERS_HINT = "install the peers extra: pip install 'redbench[peers]'"


class SubSteppedPeer(Method):
    """A peer driven at its own internal period ``substep`` (s), as the QP IK: a sample longer than it is split into
    ``n = ⌈dt/substep⌉`` sub-steps towards targets interpolated from the previous sample's (``interpolate_target``).
    A subclass sets ``self.problem`` and ``self.previous`` (the path's start target) in ``reset`` and implements
    ``sub_step(goal, t, dt)`` and ``current()`` (its configuration, in the robot's joint order)."""

    def step(self, target, t: float, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / self.p["substep"] - 1e-9))
        for j in range(1, n + 1):
            goal = target if j == n else interpolate_target(self.problem, self.previous, target, j / n)
            self.sub_step(goal, t - dt + j * dt / n, dt / n)
        self.previous = target
        return self.current()

    def sub_step(self, goal, t: float, dt: float) -> None:
        raise NotImplementedError

    def current(self) -> np.ndarray:
        raise NotImplementedError


class PinkIK(SubSteppedPeer):
    name = "pink"
    summary = ("pink's QP differential IK: frame task, posture task, limits, collision barrier over the scene's "
               "pairs (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pink",), install_hint=PEERS_HINT)
    departures = (
        "SelfCollisionBarrier safe_displacement_gain 0 (pink's default 1.0): at 1.0 the safe displacement pulls the "
        "arm off the path, S1 and S2 end-point errors 54.9 and 64.5 mm",
        "barrier gain 10 (pink's default 1.0): at 1.0 the barrier stalls the window task",
        "barrier d_min 0.2 mm (pink's default 20 mm): the QP IK's d_s, so both keep the same distance",
        "10 ms sub-steps towards interpolated targets (pink integrates one solve_ik per call): as the QP IK, on "
        "scenes sampled at 100 ms",
        "posture task towards q0 at cost 1e-3 (pink's examples add a posture task; its cost is the user's)",
        "closest_pairs 0: the barrier over every robot-obstacle pair (pink's examples); closest_pairs = N holds the N "
        "closest (pink's n_collision_pairs), the same trajectory at less cost",
    )
    params = (
        Param("solver", str, "daqp", "", "qpsolvers solver (daqp, as the QP IK)"),
        Param("position_cost", float, 1.0, "cost/m", "weight of the frame task's position error"),
        Param("orientation_cost", float, 1.0, "cost/rad", "weight of the orientation error (pose task only)"),
        Param("task_gain", float, 1.0, "", "α_f: fraction of the frame error corrected per step", low=0.0, high=1.0),
        Param("posture_cost", float, 1e-3, "cost/rad", "weight of the posture task towards q0", low=0.0),
        Param("damping", float, 1e-12, "", "μ, pink's Tikhonov damping", low=0.0),
        Param("barriers", bool, True, "", "pink's SelfCollisionBarrier over the scene's robot-obstacle pairs"),
        Param("barrier_gain", float, 10.0, "", "the barrier's gain (tuned: 1.0 stalls the window task)", low=0.0),
        Param("safe_displacement_gain", float, 0.0, "", "the barrier's safe displacement gain (1.0 pins the arm)",
              low=0.0),
        Param("d_min", float, 2e-4, "m", "distance the barrier keeps (the QP IK's d_s)", low=0.0),
        Param("closest_pairs", int, 0, "", "N: the barrier holds the N closest robot-obstacle pairs (pink's "
              "n_collision_pairs; 0: every pair)", low=0),
        Param("substep", float, 0.01, "s", "internal period, as the QP IK's: a longer sample is split", low=1e-5),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.tasks import FrameTask, PostureTask

        self.pink, self.problem = pink, problem
        robot, p = problem.robot, self.p
        model = robot.model.copy()  # pink writes onto the model it is handed
        geometry = problem.distance_model.geometry.clone()
        self.configuration = pink.Configuration(model, model.createData(), np.array(q0, float),
                                                collision_model=geometry, collision_data=pin.GeometryData(geometry))
        self.frame = robot.model.frames[robot.task_frame_id].name
        position = [p["position_cost"]] * 2 + [0.0] if problem.task_space == "xy" else p["position_cost"]
        orientation = p["orientation_cost"] if problem.task_space == "pose" else 0.0
        self.task = FrameTask(self.frame, position_cost=position, orientation_cost=orientation, gain=p["task_gain"])
        self.posture = PostureTask(cost=p["posture_cost"])
        self.posture.set_target(np.array(q0, float))
        self.start = self.configuration.get_transform_frame_to_world(self.frame).copy()
        pairs = len(geometry.collisionPairs)
        pairs = min(pairs, p["closest_pairs"]) if p["closest_pairs"] else pairs
        self.barriers = [SelfCollisionBarrier(n_collision_pairs=pairs, gain=p["barrier_gain"],
                                              safe_displacement_gain=p["safe_displacement_gain"],
                                              d_min=p["d_min"])] if p["barriers"] else None
        self.previous = problem.target(problem.path.start)

    def target_pose(self, target) -> pin.SE3:
        """The frame task's target: the pose itself, or the sample's position with q0's orientation
        (and, for ``xy``, q0's height)."""
        if isinstance(target, pin.SE3):
            return target
        return pin.SE3(self.start.rotation, _task_position(self.start.translation, target))

    def current(self) -> np.ndarray:
        return self.configuration.q.copy()

    def sub_step(self, goal, t: float, dt: float) -> None:
        """One ``solve_ik`` towards ``goal`` over ``dt`` (s), integrated into the configuration."""
        self.task.set_target(self.target_pose(goal))
        try:
            velocity = self.pink.solve_ik(self.configuration, [self.task, self.posture], dt, solver=self.p["solver"],
                                          damping=self.p["damping"], barriers=self.barriers)
        except self.pink.exceptions.PinkError as exc:
            raise MethodFailure(f"pink: {type(exc).__name__}: {exc}") from None
        self.configuration.update(self.configuration.integrate(velocity, dt))


def _add_kinematic_urdf(plant, robot) -> None:
    """Add the robot's URDF to a Drake plant, kinematics only (visual, collision and mimic elements
    removed: the distances stay coal's), its root welded to the world (unless the URDF has a ``world``
    link, which Drake takes as its own world) and every joint the Pinocchio
    model does not have (the Panda's fingers) made fixed."""
    import re
    from pathlib import Path

    from pydrake.multibody.parsing import Parser

    text = Path(robot.urdf_path).read_text()
    text = re.sub(r"<visual\b.*?</visual>|<collision\b.*?</collision>|<mimic[^>]*/>", "", text, flags=re.S)
    for name in re.findall(r'<joint\s+name="([^"]+)"\s+type="(?:prismatic|revolute|continuous)"', text):
        if name not in robot.joint_names:
            text = re.sub(rf'(<joint\s+name="{re.escape(name)}"\s+type=")\w+(")', r"\1fixed\2", text)
    (instance,) = Parser(plant).AddModelsFromString(text, "urdf")
    if not re.search(r'<link\s+name="world"\s*/?>', text):  # a URDF with a world link is attached by its joints
        plant.WeldFrames(plant.world_frame(), plant.get_body(plant.GetBodyIndices(instance)[0]).body_frame())
    _add_task_frame(plant, robot)


def _add_task_frame(plant, robot) -> None:
    """The robot's task frame as a Drake ``FixedOffsetFrame`` where the URDF has no link of that name (a frame
    the robot's Pinocchio model adds, such as the iiwa's flange): on the Pinocchio frame's parent link, at the
    same placement."""
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.tree import FixedOffsetFrame

    if plant.HasFrameNamed(robot.task_frame):
        return
    frame = robot.model.frames[robot.task_frame_id]
    placement, parent = frame.placement, robot.model.frames[frame.parentFrame]
    while not plant.HasFrameNamed(parent.name):  # up the chain of Pinocchio frames to one the URDF has
        if parent.name == "universe":
            raise MethodFailure(f"task frame {robot.task_frame!r}: no parent frame in the URDF")
        placement, parent = parent.placement * placement, robot.model.frames[parent.parentFrame]
    plant.AddFrame(FixedOffsetFrame(robot.task_frame, plant.GetFrameByName(parent.name),
                                    RigidTransform(RotationMatrix(placement.rotation), placement.translation)))


def _position_index(plant, robot) -> list[int]:
    """Per Pinocchio joint, the index of its position in the finalized plant."""
    return [plant.GetJointByName(name).position_start() for name in robot.joint_names]


def _task_position(start_translation: np.ndarray, target) -> np.ndarray:
    """The world position a position task asks for: the target's coordinates, the rest (an ``xy``
    task's height) held at q0's."""
    position = np.array(start_translation, float)
    position[: len(target)] = target
    return position


def drake_kinematic_plant(robot):
    """A finalized kinematic Drake MultibodyPlant of the robot (``_add_kinematic_urdf``) and, per
    Pinocchio joint, the index of its position in the plant."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    _add_kinematic_urdf(plant, robot)
    plant.Finalize()
    return plant, _position_index(plant, robot)


class DrakeDiffIK(SubSteppedPeer):
    name = "drake-diffik"
    summary = ("Drake's DoDifferentialInverseKinematics on the same URDF: end-effector pose feedback, joint "
               "position and velocity limits (obstacles and H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT)
    departures = (
        "10 ms sub-steps towards interpolated targets (DoDifferentialInverseKinematics is one solve per call): as the "
        "QP IK and pink; at one solve per 100 ms sample S1's error is 0.164 mm instead of 0.0016 mm (the peers "
        "matrix runs both)",
        "kStuck integrates the velocity returned, as Drake's DifferentialInverseKinematicsIntegrator does (counted "
        "in the diagnostics); kNoSolution fails the cell",
        "no obstacles: DoDifferentialInverseKinematics has no collision constraint",
    )
    params = (
        Param("joint_centering_gain", float, 0.0, "1/s", "K: pull towards q0 in the null space", low=0.0),
        Param("substep", float, 0.01, "s", "internal period, as the QP IK's and pink's: a longer sample is split "
              "into sub-steps towards interpolated targets", low=1e-5),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        from pydrake.multibody.inverse_kinematics import (
            DifferentialInverseKinematicsParameters,
            DifferentialInverseKinematicsStatus,
        )

        robot = problem.robot
        self.plant, self.index = drake_kinematic_plant(robot)
        self.context = self.plant.CreateDefaultContext()
        self.frame = self.plant.GetFrameByName(robot.task_frame)
        n = self.plant.num_positions()
        self.params = DifferentialInverseKinematicsParameters(n, self.plant.num_velocities())
        lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
        lower[self.index], upper[self.index] = robot.q_lower, robot.q_upper
        v_max = np.full(n, np.inf)
        v_max[self.index] = robot.v_max
        self.params.set_joint_position_limits((lower, upper))
        self.params.set_joint_velocity_limits((-v_max, v_max))
        self.params.set_joint_centering_gain(self.p["joint_centering_gain"] * np.eye(n))
        # Drake's spatial velocity is [ω; v], expressed in the end-effector frame E
        flags = {"xy": [False, False, False, True, True, False], "xyz": [False] * 3 + [True] * 3, "pose": [True] * 6}
        self.params.set_end_effector_velocity_flag(flags[problem.task_space])
        self.solved = DifferentialInverseKinematicsStatus.kSolutionFound
        self.stuck = DifferentialInverseKinematicsStatus.kStuck
        self.stuck_steps = 0
        self.problem = problem
        self.previous = problem.target(problem.path.start)
        self.positions = np.zeros(n)
        self.positions[self.index] = q0
        self.params.set_nominal_joint_position(self.positions.copy())
        self.plant.SetPositions(self.context, self.positions)
        self.start = self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), self.frame)

    def diagnostics(self) -> dict[str, float]:
        """The sub-steps at which Drake reported ``kStuck`` (and the velocity it returned was integrated)."""
        return {"stuck_steps": self.stuck_steps}

    def current(self) -> np.ndarray:
        return self.positions[self.index].copy()

    def sub_step(self, goal, t: float, dt: float) -> None:
        """One ``DoDifferentialInverseKinematics`` towards ``goal`` over ``dt`` (s). ``kStuck`` (the QP's
        velocity is much smaller than asked for) keeps integrating the velocity returned, as Drake's own
        ``DifferentialInverseKinematicsIntegrator`` does; ``kNoSolution`` fails the cell."""
        from pydrake.math import RigidTransform
        from pydrake.multibody.inverse_kinematics import DoDifferentialInverseKinematics

        if isinstance(goal, pin.SE3):
            desired = RigidTransform(goal.homogeneous)
        else:
            desired = RigidTransform(self.start.rotation(), _task_position(self.start.translation(), goal))
        self.params.set_time_step(dt)
        self.plant.SetPositions(self.context, self.positions)
        result = DoDifferentialInverseKinematics(self.plant, self.context, desired, self.frame, self.params)
        if result.status == self.stuck:
            self.stuck_steps += 1
        elif result.status != self.solved:
            raise MethodFailure(f"Drake DiffIK: {result.status.name} at t = {t:.4g} s")
        self.positions = self.positions + np.asarray(result.joint_velocities) * dt


def _drake_shape(shape, minimum_radius: float = 1e-6):
    """The Drake shape of a coal shape (a radius-0 segment becomes a 1 µm capsule: Drake's shapes
    need a positive size)."""
    from pydrake.geometry import Box, Capsule, Cylinder, Sphere

    kind = type(shape).__name__
    if kind == "Sphere":
        return Sphere(max(shape.radius, minimum_radius))
    if kind == "Capsule":
        return Capsule(max(shape.radius, minimum_radius), 2 * shape.halfLength)
    if kind == "Cylinder":
        return Cylinder(max(shape.radius, minimum_radius), 2 * shape.halfLength)
    if kind == "Box":
        return Box(*(2 * np.asarray(shape.halfSide)))
    raise MethodFailure(f"Drake IK: no Drake shape for coal {kind}")


def register_scene_geometry(plant, problem) -> list:
    """Register the robot's own coal shapes on its Drake bodies and the scene's obstacles on the world body
    (``_drake_shape``), before ``Finalize``; returns the robot's geometry ids."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import CoulombFriction

    robot, friction = problem.robot, CoulombFriction(0.5, 0.5)
    robot_ids = []
    for i, geom in enumerate(robot.collision_model.geometryObjects):  # the robot's own coal shapes
        body_frame = next(f for f in robot.model.frames if f.parentJoint == geom.parentJoint and f.type == pin.BODY)
        X = body_frame.placement.actInv(geom.placement)
        robot_ids.append(plant.RegisterCollisionGeometry(
            plant.GetBodyByName(body_frame.name), RigidTransform(X.homogeneous), _drake_shape(geom.geometry),
            f"robot-{i}", friction))
    for geom in problem.geometry_model.geometryObjects:  # the obstacles, fixed in the world
        if geom.name.startswith("obstacle:"):
            plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(geom.placement.homogeneous),
                                            _drake_shape(geom.geometry), geom.name, friction)
    return robot_ids


class DrakeIK(Method):
    name = "drake-ik"
    summary = ("Drake InverseKinematics per sample, one program per run updated per sample: position (or pose) "
               "constraint at the target, minimum-distance constraint to the scene's obstacles, cost on "
               "|q - q_prev|^2, warm start (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT)
    departures = (
        "minimum distance 0.2 mm and influence 20 mm: the QP IK's d_s and d_i (Drake's examples choose their own)",
        "the position constraint a box of ±1e-7 m and the orientation within 1e-6 rad (exact IK within SNOPT's "
        "tolerances)",
    )
    params = (
        Param("solver", str, "snopt", "", "snopt or ipopt (both in the drake wheel)", choices=("snopt", "ipopt")),
        Param("min_distance", float, 2e-4, "m", "lower bound on every robot-obstacle distance (the QP IK's d_s)",
              low=0.0),
        Param("influence", float, 0.02, "m", "distance beyond which a pair is ignored (the QP IK's d_i)", low=1e-6),
        Param("tolerance", float, 1e-7, "m", "half-width of the position constraint box", low=0.0),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.systems.framework import DiagramBuilder

        robot = problem.robot
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        _add_kinematic_urdf(plant, robot)
        robot_ids = register_scene_geometry(plant, problem)
        plant.Finalize()
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(self.context)).Apply(
            CollisionFilterDeclaration().ExcludeWithin(GeometrySet(robot_ids)))  # robot-obstacle pairs only
        self.plant, self.problem = plant, problem
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.index = _position_index(plant, robot)
        self.frame = plant.GetFrameByName(robot.task_frame)
        self.positions = np.zeros(plant.num_positions())
        self.positions[self.index] = q0
        plant.SetPositions(self.plant_context, self.positions)
        self.start = plant.CalcRelativeTransform(self.plant_context, plant.world_frame(), self.frame)

        self._build_program()

    def _build_program(self) -> None:
        """One program for the run (the shape of Drake's IK examples, built once): the minimum-distance
        constraint, the position constraint and the cost ``|q − q_prev|²``, whose bounds and coefficients
        :meth:`step` updates per sample; a pose task's orientation constraint is replaced per sample (Drake's
        ``OrientationConstraint`` takes its target at construction)."""
        from pydrake.multibody.inverse_kinematics import InverseKinematics
        from pydrake.solvers import IpoptSolver, SnoptSolver

        plant, p = self.plant, self.p
        self.ik = InverseKinematics(plant, self.plant_context)
        self.q = self.ik.q()
        unbounded = np.full(3, np.inf)
        self.position = self.ik.AddPositionConstraint(self.frame, np.zeros(3), plant.world_frame(), -unbounded,
                                                      unbounded)
        self.ik.AddMinimumDistanceLowerBoundConstraint(p["min_distance"], p["influence"])
        self.program = self.ik.get_mutable_prog()
        self.cost = self.program.AddQuadraticErrorCost(np.eye(len(self.positions)), self.positions, self.q)
        self.orientation = None
        self.solver = SnoptSolver() if p["solver"] == "snopt" else IpoptSolver()

    def step(self, target, t: float, dt: float) -> np.ndarray:
        from pydrake.math import RotationMatrix

        plant, p = self.plant, self.p
        plant.SetPositions(self.plant_context, self.positions)
        if isinstance(target, pin.SE3):
            position = np.asarray(target.translation)
            if self.orientation is not None:
                self.program.RemoveConstraint(self.orientation)
            self.orientation = self.ik.AddOrientationConstraint(self.frame, RotationMatrix(), plant.world_frame(),
                                                                RotationMatrix(np.asarray(target.rotation)), 1e-6)
        else:
            position = _task_position(self.start.translation(), target)
        lower, upper = position - p["tolerance"], position + p["tolerance"]
        if self.problem.task_space == "xy":  # the height is free for a planar task
            lower[2], upper[2] = -np.inf, np.inf
        self.position.evaluator().UpdateLowerBound(lower)
        self.position.evaluator().UpdateUpperBound(upper)
        # |q − q_prev|² = ½ qᵀ(2I)q − 2 q_prevᵀ q + q_prevᵀ q_prev
        self.cost.evaluator().UpdateCoefficients(2.0 * np.eye(len(self.positions)), -2.0 * self.positions,
                                                 float(self.positions @ self.positions))
        self.program.SetInitialGuess(self.q, self.positions)
        result = self.solver.Solve(self.program, self.positions, None)
        if not result.is_success():
            raise MethodFailure(f"Drake IK ({p['solver']}): {result.get_solution_result()} at t = {t:.4g} s")
        self.positions = result.GetSolution(self.q)
        return self.positions[self.index].copy()
