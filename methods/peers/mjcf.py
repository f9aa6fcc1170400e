"""The problem's robot, task frame and obstacles written out as MJCF for MuJoCo (the ``mink`` peer's model): one
body per joint at the joint's placement, its hinge or slide axis and range, the robot's own collision shapes as
geoms on their joints' bodies (a radius-0 planar link becomes a 1 µm capsule: MuJoCo's capsules need a radius),
the task frame as a site, and the scene's obstacles as geoms of a mocap body fixed in the world."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from redbench import MethodFailure

AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
MINIMUM_RADIUS_M = 1e-6


def _vector(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def _placement(placement: pin.SE3) -> str:
    """``pos`` and ``quat`` (w x y z) attributes of a placement."""
    q = pin.Quaternion(placement.rotation)
    return f'pos="{_vector(placement.translation)}" quat="{_vector((q.w, q.x, q.y, q.z))}"'


def _geom(name: str, placement: pin.SE3, shape, extra: str = "") -> str:
    """A MuJoCo geom of a coal shape (MuJoCo's capsules and cylinders lie along z, as coal's)."""
    kind = type(shape).__name__
    if kind == "Sphere":
        size, mj = f"{max(shape.radius, MINIMUM_RADIUS_M):.17g}", "sphere"
    elif kind in ("Capsule", "Cylinder"):
        size, mj = f"{max(shape.radius, MINIMUM_RADIUS_M):.17g} {shape.halfLength:.17g}", kind.lower()
    elif kind == "Box":
        size, mj = _vector(np.asarray(shape.halfSide)), "box"
    else:
        raise MethodFailure(f"mink: no MuJoCo geom for coal {kind}")
    return f'<geom name="{name}" type="{mj}" size="{size}" {_placement(placement)} {extra}/>'


def _joint(model: pin.Model, j: int) -> str:
    """The MJCF joint of Pinocchio joint j: hinge or slide, its axis and range."""
    joint = model.joints[j]
    kind = joint.shortname().removeprefix("JointModel")
    if kind in ("RevoluteUnaligned", "PrismaticUnaligned"):
        axis = joint.extract().axis
    elif kind[-1] in AXES and kind[:-1] in ("R", "P"):
        axis = AXES[kind[-1]]
    else:
        raise MethodFailure(f"mink: joint {model.names[j]!r} ({joint.shortname()}) has no MJCF counterpart here")
    mj = "hinge" if kind.startswith("R") else "slide"
    i = model.idx_qs[j]
    low, high = model.lowerPositionLimit[i], model.upperPositionLimit[i]
    return (f'<joint name="{model.names[j]}" type="{mj}" axis="{_vector(axis)}" limited="true" '
            f'range="{low:.17g} {high:.17g}"/>')


def mjcf_of(problem) -> tuple[str, list[str], list[str]]:
    """The MJCF of the problem's robot, task site and obstacles; and the names of the robot's and the
    obstacles' geoms."""
    robot = problem.robot
    model = robot.model
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(model.parents[j], []).append(j)
    robot_geoms = [f"robot-{i}" for i in range(len(robot.collision_model.geometryObjects))]
    frame = model.frames[robot.task_frame_id]

    def body(j: int) -> str:
        inertial = '<inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>'  # kinematics only
        inner = [inertial, _joint(model, j)]
        inner += [_geom(f"robot-{i}", g.placement, g.geometry, 'contype="1" conaffinity="1"')
                  for i, g in enumerate(robot.collision_model.geometryObjects) if g.parentJoint == j]
        if frame.parentJoint == j:
            inner.append(f'<site name="task" {_placement(frame.placement)} size="0.001"/>')
        inner += [body(c) for c in children.get(j, [])]
        return f'<body name="{model.names[j]}" {_placement(model.jointPlacements[j])}>' + "".join(inner) + "</body>"

    obstacles, world = [], []
    for g in problem.geometry_model.geometryObjects:
        if g.name.startswith("obstacle:"):
            name = f"obstacle-{len(obstacles)}"
            obstacles.append(name)
            world.append(_geom(name, g.placement, g.geometry, 'contype="1" conaffinity="1"'))
    fixed = [_geom(f"robot-{i}", g.placement, g.geometry, 'contype="1" conaffinity="1"')
             for i, g in enumerate(robot.collision_model.geometryObjects) if g.parentJoint == 0]
    tree = "".join(body(c) for c in children.get(0, []))
    # the obstacles on a mocap body: mink leaves out every pair of a body and its weld's parent, so obstacles on
    # the world body would never meet the robot's first moving link (the UR5's pedestal, the Panda's link 1)
    text = (f'<mujoco model="redbench"><compiler angle="radian" autolimits="true"/>'
            f'<worldbody>{"".join(fixed)}<body name="obstacles" mocap="true">{"".join(world)}</body>{tree}'
            f'</worldbody></mujoco>')
    return text, robot_geoms, obstacles
