"""The ``drake-ik`` peer: Drake's ``InverseKinematics`` solved per sample with a minimum-distance constraint."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, Method, MethodFailure, Param, Requirements
from redbench.methods.peers import PEERS_HINT
from redbench.methods.peers.drake_plant import _add_kinematic_urdf, _position_index, register_scene_geometry
from redbench.methods.peers.substeps import task_position


class DrakeIK(Method):
    name = "drake-ik"
    summary = ("Drake InverseKinematics per sample, one program per run updated per sample: position (or pose) "
               "constraint at the target, minimum-distance constraint to the scene's obstacles, cost on "
               "|q - q_prev|^2, warm start (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pydrake",), install_hint=PEERS_HINT,
                            urdf=True)
    departures = (
        "minimum distance 0.2 mm and influence distance 20 mm: the QP IK's d_s and d_i (Drake's examples choose "
        "their own bound; its influence offset defaults to 10 mm beyond the bound, here 19.8 mm so the influence "
        "distance is 20 mm)",
        "no joint-velocity bound: InverseKinematics is position-level and Drake's IK examples add none (the "
        "harness's executability metrics judge the speed of every method alike)",
        "a SNOPT (or IPOPT) result other than success fails the cell with its words, no retry from another guess "
        "(Drake's examples do not retry; on iiwa-shelf SNOPT stops at its default iteration limit)",
        "the position constraint a box of ±1e-7 m and the orientation within 1e-6 rad (exact IK within SNOPT's "
        "tolerances)",
    )
    params = (
        Param("solver", str, "snopt", "", "snopt or ipopt (both in the drake wheel)", choices=("snopt", "ipopt")),
        Param("min_distance", float, 2e-4, "m", "lower bound on every robot-obstacle distance (the QP IK's d_s)",
              low=0.0),
        Param("influence", float, 0.02, "m", "distance beyond which a pair is ignored (the QP IK's d_i; more than "
              "min_distance)", low=1e-6),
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
        if p["influence"] <= p["min_distance"]:
            raise MethodFailure(f"drake-ik: influence {p['influence']:g} m must exceed min_distance "
                                f"{p['min_distance']:g} m")
        # Drake's second argument is the offset of the influence distance beyond the bound
        self.ik.AddMinimumDistanceLowerBoundConstraint(p["min_distance"], p["influence"] - p["min_distance"])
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
            position = task_position(self.start.translation(), target)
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
