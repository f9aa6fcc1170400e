"""Peers: the methods users would pick instead, through the same harness (optional dependencies).

``pink`` (pin-pink, the ``peers`` extra): pink's QP differential IK. Per sample, with ``Δq = v dt``:

``min_Δq ½‖W_f (J_f Δq + α_f e_f)‖² + ½‖w_p (Δq + α_p e_p)‖² + ½ μ ‖Δq‖²``

subject to pink's configuration and velocity limits and, with ``barriers``, its
``SelfCollisionBarrier`` (a control barrier function on the distances of the collision pairs of the
geometry model it is handed: here the scene's robot–obstacle pairs). ``e_f = log6(T_b⁻¹ T_t)`` is the
frame task's body-twist error to the target pose (position of the path sample; orientation held at
q0's for the position tasks, with orientation cost 0), ``J_f = −Jlog6(T_t⁻¹ T_b) J_b``, ``W_f`` the
position cost (``[1, 1, 0]`` for a planar ``xy`` task: z is free) and the orientation cost;
``e_p = q − q0``. What pink cannot express: the paper's H_v criterion (the barrier keeps distances
above d_min, it does not optimise them), and exact tracking.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, Method, MethodFailure, Param, Requirements, interpolate_target

PEERS_HINT = "install the peers extra: pip install 'redbench[peers]'"


class PinkIK(Method):
    name = "pink"
    summary = ("pink's QP differential IK: frame task, posture task, limits, collision barrier over the scene's "
               "pairs (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pink",), install_hint=PEERS_HINT)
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
        self.barriers = [SelfCollisionBarrier(n_collision_pairs=len(geometry.collisionPairs), gain=p["barrier_gain"],
                                              safe_displacement_gain=p["safe_displacement_gain"],
                                              d_min=p["d_min"])] if p["barriers"] else None
        self.previous = problem.target(problem.path.start)

    def target_pose(self, target) -> pin.SE3:
        """The frame task's target: the pose itself, or the sample's position with q0's orientation
        (and, for ``xy``, q0's height)."""
        if isinstance(target, pin.SE3):
            return target
        position = self.start.translation.copy()
        position[: len(target)] = target
        return pin.SE3(self.start.rotation, position)

    def step(self, target, t: float, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / self.p["substep"] - 1e-9))
        for j in range(1, n + 1):
            goal = target if j == n else interpolate_target(self.problem, self.previous, target, j / n)
            self.sub_step(goal, dt / n)
        self.previous = target
        return self.configuration.q.copy()

    def sub_step(self, goal, dt: float) -> None:
        """One ``solve_ik`` towards ``goal`` over ``dt`` (s), integrated into the configuration."""
        self.task.set_target(self.target_pose(goal))
        try:
            velocity = self.pink.solve_ik(self.configuration, [self.task, self.posture], dt, solver=self.p["solver"],
                                          damping=self.p["damping"], barriers=self.barriers, safety_break=False)
        except self.pink.exceptions.PinkError as exc:
            raise MethodFailure(f"pink: {type(exc).__name__}: {exc}") from None
        self.configuration.update(self.configuration.integrate(velocity, dt))


def drake_kinematic_plant(robot):
    """A finalized Drake MultibodyPlant of the robot's URDF, kinematics only (visual and collision
    elements removed: the distances stay coal's), its root welded to the world and every joint the
    Pinocchio model does not have (the Panda's fingers) made fixed; and, per Pinocchio joint, the
    index of its position in the plant."""
    import re
    from pathlib import Path

    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    text = Path(robot.urdf_path).read_text()
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>|<mimic[^>]*/>", "", text, flags=re.S)
    for name in re.findall(r'<joint\s+name="([^"]+)"\s+type="(?:prismatic|revolute|continuous)"', text):
        if name not in robot.joint_names:
            text = re.sub(rf'(<joint\s+name="{re.escape(name)}"\s+type=")\w+(")', r"\1fixed\2", text)
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModelsFromString(text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.get_body(plant.GetBodyIndices(instance)[0]).body_frame())
    plant.Finalize()
    index = [plant.GetJointByName(name).position_start() for name in robot.joint_names]
    return plant, index


class DrakeDiffIK(Method):
    name = "drake-diffik"
    summary = ("Drake's DoDifferentialInverseKinematics on the same URDF: end-effector pose feedback, joint "
               "position and velocity limits (obstacles and H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT)
    params = (
        Param("joint_centering_gain", float, 0.0, "1/s", "K: pull towards q0 in the null space", low=0.0),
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
        self.q = np.array(q0, float)
        self.positions = np.zeros(n)
        self.positions[self.index] = self.q
        self.nominal = self.positions.copy()
        self.params.set_nominal_joint_position(self.nominal)
        self.plant.SetPositions(self.context, self.positions)
        self.start = self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), self.frame)

    def step(self, target, t: float, dt: float) -> np.ndarray:
        from pydrake.math import RigidTransform
        from pydrake.multibody.inverse_kinematics import DoDifferentialInverseKinematics

        if isinstance(target, pin.SE3):
            desired = RigidTransform(target.homogeneous)
        else:
            position = self.start.translation().copy()
            position[: len(target)] = target
            desired = RigidTransform(self.start.rotation(), position)
        self.params.set_time_step(dt)
        self.plant.SetPositions(self.context, self.positions)
        result = DoDifferentialInverseKinematics(self.plant, self.context, desired, self.frame, self.params)
        if result.status != self.solved:
            raise MethodFailure(f"Drake DiffIK: {result.status.name} at t = {t:.4g} s")
        self.positions = self.positions + np.asarray(result.joint_velocities) * dt
        return self.positions[self.index].copy()
