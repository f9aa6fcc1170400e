"""The robot as a kinematic Drake ``MultibodyPlant`` of its own URDF, and the robot's coal shapes and the
scene's obstacles as Drake collision geometry: what the Drake peers share."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench import MethodFailure


def _add_kinematic_urdf(plant, robot) -> None:
    """Add the robot's URDF to a Drake plant, kinematics only (visual, collision and mimic elements
    removed: the distances stay coal's), its root welded to the world (unless the URDF has a ``world``
    link, which Drake takes as its own world) and every joint the Pinocchio
    model does not have (the Panda's fingers) made fixed."""
    import re

    from pydrake.multibody.parsing import Parser

    text = robot.urdf_text()  # continuous joints as the suite reads them: revolute within ±2π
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


def drake_kinematic_plant(robot):
    """A finalized kinematic Drake MultibodyPlant of the robot (``_add_kinematic_urdf``) and, per
    Pinocchio joint, the index of its position in the plant."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    _add_kinematic_urdf(plant, robot)
    plant.Finalize()
    return plant, _position_index(plant, robot)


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
    (``_drake_shape``), before ``Finalize``; returns the robot's geometry ids. A shape fixed to the world (on
    no joint: a base, a pedestal) is left out: no motion changes its distances, and where the URDF has a
    ``world`` link Drake takes its body for the world itself, so the shape would be an obstacle to the arm
    (the xArm's base capsule against its link 1, −57 mm at q0, an infeasible collision constraint)."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import CoulombFriction

    robot, friction = problem.robot, CoulombFriction(0.5, 0.5)
    robot_ids = []
    for i, geom in enumerate(robot.collision_model.geometryObjects):  # the robot's own coal shapes
        if geom.parentJoint == 0:
            continue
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
