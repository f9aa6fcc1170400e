"""The ``drake-diffik`` peer: Drake's ``DoDifferentialInverseKinematics`` on the same URDF (no obstacles)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, MethodFailure, Param, Requirements
from redbench.methods.failures import LibraryFailures
from redbench.methods.peers import PEERS_HINT
from redbench.methods.peers.drake_plant import drake_kinematic_plant
from redbench.methods.peers.substeps import SubSteppedPeer, task_position


class DrakeDiffIK(SubSteppedPeer):
    name = "drake-diffik"
    summary = ("Drake's DoDifferentialInverseKinematics on the same URDF: end-effector pose feedback, joint "
               "position and velocity limits (obstacles and H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT,
                            urdf=True)
    departures = (
        "10 ms sub-steps towards interpolated targets (DoDifferentialInverseKinematics is one solve per call): as the "
        "QP IK and pink; at one solve per 100 ms sample S1's error is 0.164 mm instead of 0.0016 mm (the peers "
        "matrix runs both)",
        "kStuck integrates the velocity returned, as Drake's DifferentialInverseKinematicsIntegrator does (counted "
        "as library_failures beside the metrics); kNoSolution fails the cell",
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
        self.failures = LibraryFailures()
        self.problem = problem
        self.previous = problem.target(problem.path.start)
        self.positions = np.zeros(n)
        self.positions[self.index] = q0
        self.params.set_nominal_joint_position(self.positions.copy())
        self.plant.SetPositions(self.context, self.positions)
        self.start = self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(), self.frame)

    def diagnostics(self) -> dict[str, float]:
        """The sub-steps at which Drake reported ``kStuck`` (and the velocity it returned was integrated):
        ``library_failures`` and the time of the first."""
        return self.failures.diagnostics()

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
            desired = RigidTransform(self.start.rotation(), task_position(self.start.translation(), goal))
        self.params.set_time_step(dt)
        self.plant.SetPositions(self.context, self.positions)
        result = DoDifferentialInverseKinematics(self.plant, self.context, desired, self.frame, self.params)
        if result.status == self.stuck:
            self.failures.record(t, "kStuck")
        elif result.status != self.solved:
            raise MethodFailure(f"Drake DiffIK: {result.status.name} at t = {t:.4g} s")
        self.positions = self.positions + np.asarray(result.joint_velocities) * dt
