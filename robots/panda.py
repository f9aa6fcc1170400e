"""Franka Panda from example-robot-data: fingers locked (7 DOF), capsule collision model.

The model is ``example_robot_data.load("panda_collision")`` (13 capsules and 6 spheres),
reduced with ``pin.buildReducedModel`` to lock both finger joints at 0. Task frame
``panda_hand_tcp``. There is no analytic manifold here: methods that need one use a numeric
manifold (lock θs, solve the other joints).

Self-motion variable: for ``xyz`` (r = 4) joints 3, 5, 6, 7, so that joints 1, 2, 4 place the
point; for ``pose`` (r = 1) joint 7.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench.robots.base import Robot

FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


def build() -> Robot:
    import example_robot_data

    full = example_robot_data.load("panda_collision")
    locked = [full.model.getJointId(n) for n in FINGER_JOINTS]
    q_ref = pin.neutral(full.model)
    model, geometry = pin.buildReducedModel(full.model, full.collision_model, locked, q_ref)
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
        planar=False,
        draw_frames=("panda_joint1", "panda_joint2", "panda_joint4", "panda_joint6", "panda_hand_tcp"),
        urdf_path=str(full.urdf),
    )


def neutral_posture() -> np.ndarray:
    """A common Panda 'ready' posture (rad), well inside the limits."""
    return np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
