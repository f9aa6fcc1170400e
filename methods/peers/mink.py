"""The ``mink`` peer: mink's differential IK (MuJoCo kinematics) on the same robot and obstacles.

The robot's Pinocchio model is written out as MJCF (:func:`redbench.methods.peers.mjcf.mjcf_of`), the scene's
obstacles as geoms of a mocap body fixed in the world. Per 10 ms sub-step, with ``Δq = v dt``, mink solves (daqp)

``min_Δq ½‖W_f (J_f Δq + α_f e_f)‖² + ½‖w_p (Δq + α_p e_p)‖² + ½ μ ‖Δq‖²``

with ``e_f = log(T_b⁻¹ T_t)`` the site's body-twist error to the target (position of the target, q0's
orientation for position tasks; orientation cost 0 there), subject to its ConfigurationLimit, its
VelocityLimit (the URDF's velocity limits) and its CollisionAvoidanceLimit between every robot geom and
every obstacle (minimum distance the QP IK's d_s, detection distance its d_i). The distances mink keeps are
MuJoCo's; the harness measures with coal. What it cannot express: the paper's H_v criterion, exact tracking.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, MethodFailure, Param, Requirements
from redbench.methods.peers import PEERS_HINT
from redbench.methods.peers.mjcf import mjcf_of
from redbench.methods.peers.substeps import SubSteppedPeer, task_position


class MinkIK(SubSteppedPeer):
    name = "mink"
    summary = ("mink's QP differential IK on MuJoCo kinematics: frame task, posture task, configuration and velocity "
               "limits, collision avoidance against the scene's obstacles (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("mink", "mujoco"),
                            install_hint=PEERS_HINT)
    departures = (
        "the robot compiled from its Pinocchio model into MJCF with the robot's coal shapes as geoms (mink's users "
        "bring an MJCF): the same kinematics, checked against Pinocchio's FK",
        "CollisionAvoidanceLimit minimum distance 0.2 mm and detection distance 20 mm (mink's defaults 5 mm and "
        "10 mm): the QP IK's d_s and d_i; the peers and spatial matrices also run mink at its defaults, beside. "
        "mink 1.3.0 bounds a step's normal displacement by gain·(d − d_min)/dt while its variable is the "
        "displacement, so at 10 ms a step may close 85 times the remaining margin (README, Peers; "
        "scripts/mink-collision-bound.py): the 5 mm minimum distance is the buffer that absorbs it",
        "VelocityLimit at the robot's published joint velocity limits (mink's default limit is its "
        "ConfigurationLimit alone; its arm examples add a VelocityLimit), as the QP IK and pink are bounded",
        "10 ms sub-steps towards interpolated targets (mink integrates one solve_ik per call): as the QP IK and pink",
        "posture task towards q0 at cost 1e-3 and solver daqp: pink's set-up here (mink's examples add a posture "
        "task; its cost is the user's)",
    )
    params = (
        Param("solver", str, "daqp", "", "qpsolvers solver (daqp, as the QP IK and pink)"),
        Param("position_cost", float, 1.0, "cost/m", "weight of the frame task's position error"),
        Param("orientation_cost", float, 1.0, "cost/rad", "weight of the orientation error (pose task only)"),
        Param("posture_cost", float, 1e-3, "cost/rad", "weight of the posture task towards q0", low=0.0),
        Param("damping", float, 1e-12, "", "μ, mink's Tikhonov damping (mink's default)", low=0.0),
        Param("collisions", bool, True, "", "mink's CollisionAvoidanceLimit between the robot and the obstacles"),
        Param("d_safety", float, 2e-4, "m", "the collision limit's minimum distance (the QP IK's d_s)", low=0.0),
        Param("d_influence", float, 0.02, "m", "the collision limit's detection distance (the QP IK's d_i)", low=0.0),
        Param("substep", float, 0.01, "s", "internal period, as the QP IK's: a longer sample is split", low=1e-5),
        PERIOD_PARAM,
    )

    def reset(self, problem, q0: np.ndarray) -> None:
        import mink
        import mujoco

        text, robot_geoms, obstacles = mjcf_of(problem)
        self.mink, self.problem, p = mink, problem, self.p
        self.model = mujoco.MjModel.from_xml_string(text)
        self.configuration = mink.Configuration(self.model, np.array(q0, float))
        position = [p["position_cost"]] * 2 + [0.0] if problem.task_space == "xy" else p["position_cost"]
        orientation = p["orientation_cost"] if problem.task_space == "pose" else 0.0
        self.task = mink.FrameTask("task", "site", position_cost=position, orientation_cost=orientation)
        self.posture = mink.PostureTask(self.model, cost=p["posture_cost"])
        self.posture.set_target(np.array(q0, float))
        robot = problem.robot
        self.limits = [mink.ConfigurationLimit(self.model),
                       mink.VelocityLimit(self.model, dict(zip(robot.joint_names, robot.v_max)))]
        if p["collisions"] and obstacles:
            self.limits.append(mink.CollisionAvoidanceLimit(
                self.model, [(robot_geoms, obstacles)], minimum_distance_from_collisions=p["d_safety"],
                collision_detection_distance=p["d_influence"]))
        start = self.configuration.get_transform_frame_to_world("task", "site")
        self.start_rotation, self.start_translation = start.rotation().as_matrix(), start.translation()
        self.previous = problem.target(problem.path.start)

    def target_pose(self, goal):
        """The frame task's target: the pose, or the position with q0's orientation (and, for ``xy``, height)."""
        SE3, SO3 = self.mink.SE3, self.mink.SO3
        if isinstance(goal, pin.SE3):
            return SE3.from_rotation_and_translation(SO3.from_matrix(np.asarray(goal.rotation)),
                                                     np.asarray(goal.translation))
        return SE3.from_rotation_and_translation(SO3.from_matrix(self.start_rotation),
                                                 task_position(self.start_translation, goal))

    def current(self) -> np.ndarray:
        return np.array(self.configuration.q, float)

    def sub_step(self, goal, t: float, dt: float) -> None:
        """One ``solve_ik`` towards ``goal`` over ``dt`` (s), integrated into the configuration."""
        self.task.set_target(self.target_pose(goal))
        try:
            velocity = self.mink.solve_ik(self.configuration, [self.task, self.posture], dt, self.p["solver"],
                                          damping=self.p["damping"], limits=self.limits)
        except self.mink.MinkError as exc:
            raise MethodFailure(f"mink: {type(exc).__name__}: {exc} at t = {t:.4g} s") from None
        self.configuration.integrate_inplace(velocity, dt)
