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
    """The README's worked example: example-robot-data's xArm 7 named inline (no module of the suite), its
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
