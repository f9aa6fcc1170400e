"""Each URDF loaded into Drake's MultibodyPlant gives the task frame's pose Pinocchio gives."""

import os
import re
from pathlib import Path

import numpy as np
import pytest

from redbench.robots import load_robot

# Drake is a test dependency: in CI (CI=true) a missing Drake fails this module instead of skipping it
pydrake = __import__("pydrake") if os.environ.get("CI") else pytest.importorskip("pydrake")
from pydrake.multibody.parsing import Parser  # noqa: E402
from pydrake.multibody.plant import MultibodyPlant  # noqa: E402


def drake_plant(urdf: str):
    """A finalized plant from the URDF with visual/collision elements removed (kinematics
    only: the meshes' package paths are irrelevant here)."""
    text = Path(urdf).read_text()
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", text, flags=re.S)
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModelsFromString(text, "urdf")
    if not re.search(r'<link name="world"\s*/?>', text):  # a URDF with a world link is attached already
        root = plant.get_body(plant.GetBodyIndices(instance)[0])  # the URDF's root link, fixed
        plant.WeldFrames(plant.world_frame(), root.body_frame())
    plant.Finalize()
    return plant


@pytest.mark.parametrize("name", ["planar3r", "window-manipulator", "panda", "ur5-rail"])
def test_drake_and_pinocchio_agree_on_task_frame_pose(name):
    robot = load_robot(name)
    plant = drake_plant(robot.urdf_path)
    context = plant.CreateDefaultContext()
    frame = plant.GetFrameByName(robot.task_frame)
    rng = np.random.default_rng(42)
    lo = np.maximum(robot.q_lower, -np.pi)
    hi = np.minimum(robot.q_upper, np.pi)
    for q in rng.uniform(lo, hi, size=(100, robot.nq)):
        positions = np.zeros(plant.num_positions())  # Panda fingers stay at 0, as locked
        for joint_name, value in zip(robot.joint_names, q):
            positions[plant.GetJointByName(joint_name).position_start()] = value
        plant.SetPositions(context, positions)
        pose = frame.CalcPoseInWorld(context)
        placement = robot.frame_placement(q)
        np.testing.assert_allclose(placement.translation, pose.translation(), atol=1e-9)
        np.testing.assert_allclose(placement.rotation, pose.rotation().matrix(), atol=1e-9)

