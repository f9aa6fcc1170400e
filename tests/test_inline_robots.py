"""Robots from outside the suite, named inline by a scene: a URDF, an MJCF file or an example-robot-data name.
Checked against forward kinematics by hand, the collision meshes' vertices (point-to-segment distances by hand),
the harness, and one clear line for every malformed key."""

import math
import textwrap

import numpy as np
import pytest

import redbench
from redbench.errors import SceneFileError
from redbench.robots.capsule_fit import fit_capsule

TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two-link">
  <link name="base"/>
  <link name="upper"><collision><origin xyz="0 0 0.2"/><geometry><box size="0.04 0.04 0.4"/></geometry>
    </collision></link>
  <link name="fore"><collision><origin xyz="0 0 0.15"/><geometry><box size="0.04 0.04 0.3"/></geometry>
    </collision></link>
  <link name="hand"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="wrist" type="revolute"><parent link="fore"/><child link="hand"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
</robot>
"""

TWO_LINK_MJCF = """<mujoco model="two-link">
  <compiler angle="radian"/>
  <worldbody>
    <body name="upper" pos="0 0 0.1">
      <joint name="shoulder" type="hinge" axis="0 1 0" range="-3 3"/>
      <geom type="box" size="0.02 0.02 0.2" pos="0 0 0.2"/>
      <body name="fore" pos="0 0 0.4">
        <joint name="elbow" type="hinge" axis="0 1 0" range="-3 3"/>
        <geom type="box" size="0.02 0.02 0.15" pos="0 0 0.15"/>
        <body name="hand" pos="0 0 0.3">
          <joint name="wrist" type="hinge" axis="0 1 0" range="-3 3"/>
          <site name="tip"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _scene(folder, robot_table: str, q0="[0.3, 0.6, -0.4]", task="xyz") -> str:
    path = folder / "scene.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "inline"
        unit = "m"
        task_space = "{task}"
        q0 = {q0}
        {robot_table}
        [[obstacles]]
        shape = "sphere"
        centre = [0.5, 0.0, 0.9]
        radius = 0.05
        [path]
        duration = 1.0
        parts = 10
        [[path.segments]]
        type = "line"
        to = [0.25, 0.0, 0.65]
        [criterion]
        k_p = 1.0
        lambda = 0.1
        """))
    return str(path)


def _hand_tip(q: np.ndarray) -> np.ndarray:
    """The planar chain in the x-z plane by hand: rotations about +y, links 0.4 and 0.3 m above a 0.1 m base;
    the tip is the wrist joint's origin."""
    a1, a12 = q[0], q[0] + q[1]
    return np.array([0.4 * math.sin(a1) + 0.3 * math.sin(a12), 0.0, 0.1 + 0.4 * math.cos(a1) + 0.3 * math.cos(a12)])


@pytest.mark.parametrize("kind", ["urdf", "mjcf"])
def test_a_urdf_or_mjcf_robot_named_inline_loads_with_hand_checked_kinematics(tmp_path, kind):
    (tmp_path / "arm.urdf").write_text(TWO_LINK_URDF)
    (tmp_path / "arm.xml").write_text(TWO_LINK_MJCF)
    table = (f'[robot]\nname = "two-link"\n{kind} = "arm.{"urdf" if kind == "urdf" else "xml"}"\n'
             'task_frame = "hand"\ntask_spaces = ["xyz"]\n')
    problem = redbench.load_problem(_scene(tmp_path, table, q0="[0.3, 0.6, -0.4]"))
    robot = problem.robot
    assert robot.name == "two-link" and robot.nq == 3 and not robot.manifolds
    for q in np.random.default_rng(1).uniform(-2.5, 2.5, size=(20, 3)):
        np.testing.assert_allclose(robot.frame_placement(q).translation, _hand_tip(q), atol=1e-12)
    assert len(robot.collision_model.geometryObjects) == 2  # the boxes kept as the model gives them


def test_the_xarm7_worked_example_runs_every_method_through_the_harness():
    """The worked example of docs/robots.md: example-robot-data's xArm 7 named inline (no module of the suite), its
    capsules fitted to its collision meshes; the stepwise method on the numeric manifold tracks the path as
    measured by the harness, and the other built-ins run."""
    from redbench.method.registry import make_method
    from redbench.running.cell import harness_series
    from redbench.running.simulate import simulate

    problem = redbench.load_problem("xarm7-reach")
    assert problem.robot.name == "xarm7" and problem.robot.nq == 7
    for method in ("stepwise", "gpm", "qp"):
        trajectory = simulate(problem, make_method(method, problem))
        series = harness_series(problem, trajectory, np.zeros(len(trajectory.q)))
        points = np.array([problem.robot.frame_placement(q).translation for q in trajectory.q])
        error = np.linalg.norm(points - problem.samples.points, axis=1).max()
        if method == "stepwise":
            assert error < 1e-6 and series.clearance.min() > 0.0
        assert np.isfinite(series.clearance).all()


def test_the_fitted_capsules_hold_every_collision_mesh_vertex():
    """Every vertex of the xArm 7's collision meshes (example-robot-data) lies inside its link's fitted
    capsule: point-to-segment distance by hand ≤ the radius minus most of the 2 mm margin."""
    import example_robot_data

    problem = redbench.load_problem("xarm7-reach")
    capsules = {g.name: g for g in problem.robot.collision_model.geometryObjects}
    meshes = example_robot_data.load("xarm7").collision_model.geometryObjects
    checked = 0
    for mesh in meshes:
        vertices = np.array(mesh.geometry.vertices())
        vertices = (mesh.placement.rotation @ vertices.T).T + mesh.placement.translation
        capsule = capsules[mesh.name]
        half = capsule.geometry.halfLength
        axis = capsule.placement.rotation[:, 2]
        a = capsule.placement.translation - half * axis
        b = capsule.placement.translation + half * axis
        t = np.clip((vertices - a) @ (b - a) / max((b - a) @ (b - a), 1e-300), 0.0, 1.0)
        distance = np.linalg.norm(vertices - (a + t[:, None] * (b - a)), axis=1)
        assert distance.max() <= capsule.geometry.radius - 0.0019, mesh.name
        checked += 1
    assert checked == 8


def test_fit_capsule_recovers_a_known_cylinder():
    """Points filling a cylinder of radius 5 cm and length 50 cm, turned and moved: the fit holds every point,
    its radius within 2 % of 5 cm and its axis along the cylinder's."""
    rng = np.random.default_rng(0)
    n = 4000
    t, angle, r = rng.uniform(-0.2, 0.3, n), rng.uniform(0, 2 * np.pi, n), 0.05 * np.sqrt(rng.uniform(0, 1, n))
    rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    points = np.c_[r * np.cos(angle), r * np.sin(angle), t] @ rotation.T + [0.1, 0.2, 0.3]
    capsule = fit_capsule(points)
    a, b = capsule.start, capsule.end
    s = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
    assert np.linalg.norm(points - (a + s[:, None] * (b - a)), axis=1).max() <= capsule.radius + 1e-12
    assert abs(capsule.radius - 0.05) < 0.001
    assert abs(abs((b - a) / np.linalg.norm(b - a) @ rotation[:, 2]) - 1.0) < 1e-3


@pytest.mark.parametrize("table, key", [
    ('[robot]\nerd = "no-such-arm"\ntask_frame = "x"\n', "robot.erd"),
    ('[robot]\nerd = "xarm7"\ntask_frame = "no-frame"\n'
     'self_motion = { xyz = ["joint3", "joint5", "joint6", "joint7"] }\n', "robot.task_frame"),
    ('[robot]\nerd = "xarm7"\ntask_frame = "link_eef"\nself_motion = { xyz = ["joint3"] }\n', "robot.self_motion.xyz"),
    ('[robot]\nerd = "xarm7"\nurdf = "a.urdf"\ntask_frame = "link_eef"\n', "robot.urdf"),
    ('[robot]\nurdf = "missing.urdf"\ntask_frame = "hand"\n', "robot.urdf"),
    ('[robot]\nerd = "xarm7"\ntask_frame = "link_eef"\nlocked = { nojoint = 0.0 }\n', "robot.locked.nojoint"),
    ('[robot]\nerd = "xarm7"\ntask_frame = "link_eef"\ncolour = "red"\n', "robot.colour"),
])
def test_a_malformed_robot_table_names_the_file_and_the_key(tmp_path, table, key):
    path = _scene(tmp_path, table, q0="[0, -0.2, 0, 0.8, 0, 1.0, 0]")
    with pytest.raises(SceneFileError) as caught:
        redbench.load_problem(path)
    message = str(caught.value)
    assert key in message and "scene.toml" in message and "\n" not in message


def _urdf_chain_fk(urdf_text: str, tip_link: str, angles: dict[str, float]) -> np.ndarray:
    """FK by hand from the URDF's own numbers: from the tip link up to the root, each joint's ``origin``
    (xyz, then roll-pitch-yaw as Rz(y) Ry(p) Rx(r)) times a rotation by its angle about its ``axis``
    (Rodrigues); a fixed joint is its origin alone. Returns the tip link's origin in the world (m)."""
    import xml.etree.ElementTree as ET

    def rot(axis, angle):
        k = np.asarray(axis, float) / np.linalg.norm(axis)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K

    root = ET.fromstring(urdf_text)
    by_child = {j.find("child").get("link"): j for j in root.findall("joint")}  # not a transmission's <joint>
    transforms, link = [], tip_link
    while link in by_child:
        joint = by_child[link]
        origin = joint.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        r, p, y = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        T = np.eye(4)
        T[:3, :3] = rot([0, 0, 1], y) @ rot([0, 1, 0], p) @ rot([1, 0, 0], r)
        T[:3, 3] = xyz
        if joint.get("type") in ("revolute", "continuous"):
            element = joint.find("axis")  # URDF's default axis is x
            axis = [float(v) for v in (element.get("xyz") if element is not None else "1 0 0").split()]
            M = np.eye(4)
            M[:3, :3] = rot(axis, angles[joint.get("name")])
            T = T @ M
        transforms.append(T)
        link = joint.find("parent").get("link")
    world = np.eye(4)
    for T in reversed(transforms):
        world = world @ T
    return world[:3, 3]


def test_jaco2s_continuous_joints_are_revolute_within_two_pi_and_its_fk_matches_the_urdf_by_hand():
    """Kinova's Jaco2 (example-robot-data ``kinova``) has three continuous joints, which Pinocchio gives nq = 2
    each: named inline it is a 6-joint arm (nq = nv = 6), each continuous joint revolute within ±2π with its
    URDF velocity limit kept; its task frame's FK equals the URDF chain composed by hand at 20 random
    configurations, and every method and peer tracks its path (the spatial matrix)."""
    from pathlib import Path

    from redbench.robots.urdf_joints import CONTINUOUS_RANGE_RAD

    problem = redbench.load_problem("jaco2-reach")
    robot = problem.robot
    assert robot.nq == robot.model.nv == 6 and len(problem.q0) == 6
    assert robot.continuous_joints == ("j2s6s200_joint_1", "j2s6s200_joint_4", "j2s6s200_joint_6")
    for name in robot.continuous_joints:
        i = robot.joint_names.index(name)
        assert robot.q_lower[i] == -CONTINUOUS_RANGE_RAD and robot.q_upper[i] == CONTINUOUS_RANGE_RAD
    text = Path(robot.urdf_path).read_text()
    assert 'type="continuous"' in text  # the file is untouched; only the suite's reading of it changes
    assert problem.limits.velocity is not None and np.all(problem.limits.velocity > 0)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        by_hand = _urdf_chain_fk(text, robot.task_frame, dict(zip(robot.joint_names, q)))
        np.testing.assert_allclose(robot.frame_placement(q).translation, by_hand, atol=1e-12)
    trajectory = redbench.simulate(problem, redbench.make_method("stepwise", problem))
    points = np.array([robot.frame_placement(q).translation for q in trajectory.q])
    assert trajectory.q.shape == (101, 6)
    assert np.linalg.norm(points - problem.samples.points, axis=1).max() < 1e-6
