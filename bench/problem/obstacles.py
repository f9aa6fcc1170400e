"""Obstacles as coal shapes in a Pinocchio ``GeometryModel``, paired with robot geometry.

Shapes (SI): circle → ``coal.Sphere(r)`` centred in the robot's plane (its distance to an
in-plane segment is the circle's); sphere → ``coal.Sphere(r)``; cylinder →
``coal.Cylinder(r, length)`` (axis z of its placement); box → ``coal.Box(x, y, z)`` (full
sides); point → ``coal.Sphere(0)``. Obstacles are fixed: parent joint 0 (the universe).
"""

from __future__ import annotations

import coal
import pinocchio as pin

from redbench.problem.scene import ObstacleSpec


def obstacle_shape(spec: ObstacleSpec) -> coal.CollisionGeometry:
    """The coal shape of an obstacle spec."""
    if spec.shape in ("circle", "sphere"):
        return coal.Sphere(spec.radius)
    if spec.shape == "point":
        return coal.Sphere(0.0)
    if spec.shape == "cylinder":
        return coal.Cylinder(spec.radius, spec.length)
    if spec.shape == "box":
        return coal.Box(*spec.size)
    raise ValueError(spec.shape)  # guarded by the scene reader


def obstacle_placement(spec: ObstacleSpec) -> pin.SE3:
    """World placement: translation ``centre``, rotation from roll-pitch-yaw ``rpy`` (rad)."""
    return pin.SE3(pin.rpy.rpyToMatrix(*spec.rpy), spec.centre)


def build_scene_geometry(
    robot_geometry: pin.GeometryModel, obstacles: tuple[ObstacleSpec, ...]
) -> tuple[pin.GeometryModel, list[tuple[int, int]]]:
    """A copy of the robot's geometry with the obstacles added, and one collision pair
    (robot geometry, obstacle) for every robot geometry and obstacle, in that order.

    Returns the model and the list of (robot geometry index, obstacle index) per pair.
    """
    model = robot_geometry.copy()
    n_robot = model.ngeoms
    pairs = []
    for k, spec in enumerate(obstacles):
        gid = model.addGeometryObject(pin.GeometryObject(f"obstacle:{spec.name}", 0, obstacle_placement(spec),
                                                         obstacle_shape(spec)))
        for i in range(n_robot):
            model.addCollisionPair(pin.CollisionPair(i, gid))
            pairs.append((i, k))
    return model, pairs
