"""The ``pink`` peer (pin-pink, the ``peers`` extra): pink's QP differential IK.

Per sample, with ``Δq = v dt``:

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

import numpy as np
import pinocchio as pin

from redbench import PERIOD_PARAM, MethodFailure, Param, Requirements
from redbench.methods.peers import PEERS_HINT
from redbench.methods.peers.substeps import SubSteppedPeer, task_position


class PinkIK(SubSteppedPeer):
    name = "pink"
    summary = ("pink's QP differential IK: frame task, posture task, limits, collision barrier over the scene's "
               "pairs (H_v not expressed)")
    requires = Requirements(task_spaces=("xy", "xyz", "pose"), dependencies=("pink",), install_hint=PEERS_HINT)
    departures = (
        "SelfCollisionBarrier safe_displacement_gain 0 (pink's default 1.0): at 1.0 the safe displacement pulls the "
        "arm off the path, S1 and S2 end-point errors 54.9 and 64.5 mm",
        "barrier gain 10 (pink's default 1.0): at 1.0 the barrier stalls the window task",
        "barrier d_min 0.2 mm (pink's default 20 mm): the QP IK's d_s, so both keep the same distance; the peers "
        "and spatial matrices also run pink at its barrier's defaults (gain 1, safe displacement gain 1, d_min "
        "20 mm), beside",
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
        return pin.SE3(self.start.rotation, task_position(self.start.translation, target))

    def current(self) -> np.ndarray:
        return self.configuration.q.copy()

    def sub_step(self, goal, t: float, dt: float) -> None:
        """One ``solve_ik`` towards ``goal`` over ``dt`` (s), integrated into the configuration."""
        self.task.set_target(self.target_pose(goal))
        try:
            velocity = self.pink.solve_ik(self.configuration, [self.task, self.posture], dt, solver=self.p["solver"],
                                          damping=self.p["damping"], barriers=self.barriers)
        except self.pink.exceptions.PinkError as exc:
            raise MethodFailure(f"pink: {type(exc).__name__}: {exc} at t = {t:.4g} s") from None
        self.configuration.update(self.configuration.integrate(velocity, dt))
