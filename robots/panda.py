"""Franka Panda from example-robot-data: fingers locked (7 DOF), capsule collision model.

The model is ``example_robot_data.load("panda_collision")`` (13 capsules and 6 spheres),
reduced with ``pin.buildReducedModel`` to lock both finger joints at 0. Task frame
``panda_hand_tcp``.

Self-motion variable: for ``xyz`` (r = 4) joints 3, 5, 6, 7, so that joints 1, 2, 4 place the
point (no analytic manifold: methods that need one use a numeric manifold); for ``pose`` (r = 1)
joint 7, with the analytic manifold :class:`PandaPoseManifold` (``panda_ik``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench.robots.base import ManifoldPoint, Robot, SearchedPoseManifold
from redbench.robots.panda_ik import BRANCHES, panda_ik, panda_ik_many

FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


class PandaPoseManifold(SearchedPoseManifold):
    """``q = G(T, q7, branch)`` for the Panda's ``pose`` task: the analytic IK of ``panda_ik``.

    The feasible q7 set of a pose on a branch is found by :func:`scanned_pieces` (a scan every 1 mrad
    through :meth:`configurations`, suspect strides scanned again, ends bisected to 1e-10 rad): the pieces of
    q7 where the branch's solution exists within the joint limits. The tangent comes from the Jacobian's null
    space (``jacobian_tangent``)."""

    self_motion = (6,)
    branches = BRANCHES

    def configuration(self, target: pin.SE3, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        q = panda_ik(target.rotation, target.translation, float(np.atleast_1d(theta_s)[0]), branch,
                     self.lower, self.upper)
        return ManifoldPoint(q, q is not None)

    def configurations(self, target: pin.SE3, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """:meth:`configuration` at every q7 of ``thetas`` (M,) at once (``panda_ik_many``): M × 7, NaN rows where
        infeasible; ``near`` is not needed (every joint's range is under 2π)."""
        return panda_ik_many(target.rotation, target.translation, thetas, branch, self.lower, self.upper)


def build() -> Robot:
    import example_robot_data

    full = example_robot_data.load("panda_collision")
    locked = [full.model.getJointId(n) for n in FINGER_JOINTS]
    q_ref = pin.neutral(full.model)
    model, geometry = pin.buildReducedModel(full.model, full.collision_model, locked, q_ref)
    tcp = model.getFrameId("panda_hand_tcp")
    return Robot(
        name="panda",
        model=model,
        collision_model=geometry,
        task_frame="panda_hand_tcp",
        task_spaces=("xyz", "pose"),
        self_motion_joints={
            "xyz": ("panda_joint3", "panda_joint5", "panda_joint6", "panda_joint7"),
            "pose": ("panda_joint7",),
        },
        manifolds={"pose": PandaPoseManifold(model, tcp)},
        planar=False,
        draw_frames=("panda_joint1", "panda_joint2", "panda_joint4", "panda_joint6", "panda_hand_tcp"),
        urdf_path=str(full.urdf),
    )


def neutral_posture() -> np.ndarray:
    """A common Panda 'ready' posture (rad), well inside the limits."""
    return np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
