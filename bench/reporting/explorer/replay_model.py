"""What the explorer's 3-D replay draws for a scene: the robot's joint tree (from its Pinocchio model), the
collision geometry of the robot and the scene (coal shapes and their placements), as plain JSON-able data.

Per joint (Pinocchio's order, the world excluded): its ``parent`` (0: the world), its ``placement`` in the
parent (``R`` 9 numbers row-major, ``p`` 3, m), ``kind`` R (revolute) or P (prismatic), its unit ``axis`` in
its own frame and ``q``, its index in the configuration. The page places joint j at
``oMi[j] = oMi[parent] · placement · motion(q_j)`` (a rotation about the axis by q_j, or a slide along it) and
each geometry at ``oMi[joint] · placement``, which is Pinocchio's forward kinematics written out.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
# Pinocchio's joint models the page draws: kind (R revolute, P prismatic) and axis (None: the model's own)
JOINT_KINDS = {"JointModelRX": ("R", X), "JointModelRY": ("R", Y), "JointModelRZ": ("R", Z),
               "JointModelRevoluteUnaligned": ("R", None), "JointModelPX": ("P", X), "JointModelPY": ("P", Y),
               "JointModelPZ": ("P", Z), "JointModelPrismaticUnaligned": ("P", None)}


def placement(se3: pin.SE3) -> dict:
    """An SE3 as the page reads it: ``R`` (9 numbers, row-major) and ``p`` (3, m)."""
    return {"R": np.asarray(se3.rotation).ravel().tolist(), "p": np.asarray(se3.translation).tolist()}


def _joint(model: pin.Model, j: int) -> dict | str:
    """Joint j as the page draws it, or why it cannot."""
    joint = model.joints[j]
    name = joint.shortname()
    if name not in JOINT_KINDS:
        return f"joint {model.names[j]!r} is a {name}, which the replay does not draw"
    kind, axis = JOINT_KINDS[name]
    if axis is None:
        axis = tuple(float(a) for a in np.asarray(joint.extract().axis))
    return {"parent": int(model.parents[j]), "placement": placement(model.jointPlacements[j]), "kind": kind,
            "axis": list(axis), "q": int(model.idx_qs[j])}


def geometry_shape(geometry) -> dict | None:
    """A coal shape as the page draws it (SI), or None for one it does not (meshes, half-spaces)."""
    import coal

    if isinstance(geometry, coal.Capsule):
        return {"type": "capsule", "radius": float(geometry.radius), "length": 2.0 * float(geometry.halfLength)}
    if isinstance(geometry, coal.Cylinder):
        return {"type": "cylinder", "radius": float(geometry.radius), "length": 2.0 * float(geometry.halfLength)}
    if isinstance(geometry, coal.Sphere):
        return {"type": "sphere", "radius": float(geometry.radius)}
    if isinstance(geometry, coal.Box):
        return {"type": "box", "size": (2.0 * np.asarray(geometry.halfSide)).tolist()}
    return None


def replay_model(problem, visuals=None) -> dict:
    """The scene of ``problem`` for the replay: ``joints``, ``geometries`` (name, joint, placement, shape,
    obstacle), ``planar``, and with ``visuals`` (a ``replay_meshes.VisualMeshes``) ``visual``, the id of the
    robot's visual meshes file (None where it has none; ``visual_reason`` says why where its file could not be
    read); or ``{"reason": ...}`` where a joint cannot be drawn."""
    robot = problem.robot
    model = robot.model
    joints = []
    for j in range(1, model.njoints):
        joint = _joint(model, j)
        if isinstance(joint, str):
            return {"reason": joint}
        joints.append(joint)
    geometry = problem.distance_model.geometry
    geometries = []
    for g in geometry.geometryObjects:
        shape = geometry_shape(g.geometry)
        if shape is None:
            continue
        geometries.append({"name": g.name, "joint": int(g.parentJoint), "placement": placement(g.placement),
                           "shape": shape, "obstacle": g.name.startswith("obstacle:")})
    out = {"planar": bool(robot.planar), "joints": joints, "geometries": geometries}
    if visuals is not None:
        out["visual"] = visuals.id_of(robot)
        reason = visuals.reason_of(robot)
        if reason:
            out["visual_reason"] = reason
    return out
