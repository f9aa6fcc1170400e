"""A robot's visual meshes on its own model (robots/visual.py) and as the page gets them (replay_meshes.py):
placed where the model file's own model puts them (example-robot-data's full Panda with its fingers, the plain
UR5 without the rail, the iiwa's URDF without the snapped right angles), a geometry without a frame of its
name left out and counted, every triangle kept, the 16-bit vertices within their stated bound of coal's."""

import base64
from dataclasses import replace
from pathlib import Path

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest

from redbench.problem.catalog import load_problem
from redbench.reporting.explorer.replay_meshes import QUANTA, VisualMeshes, mesh_arrays, packed_mesh, robot_visual
from redbench.robots import load_robot
from redbench.robots.ur5_rail import ur5_visual_source
from redbench.robots.visual import visual_model


def _placements(model: pin.Model, geometry: pin.GeometryModel, q: np.ndarray) -> tuple[dict, pin.Data]:
    data, geom_data = model.createData(), pin.GeometryData(geometry)
    pin.updateGeometryPlacements(model, data, geometry, geom_data, q)
    pin.updateFramePlacements(model, data)
    return {g.name: geom_data.oMg[i].homogeneous for i, g in enumerate(geometry.geometryObjects)}, data


def _worst(a: dict, b: dict) -> float:
    assert set(a) == set(b)
    return max(float(np.max(np.abs(a[n] - b[n]))) for n in a)


def test_the_pandas_meshes_are_where_example_robot_datas_full_panda_puts_them():
    robot = load_robot("panda")
    visual = visual_model(robot)
    full = example_robot_data.load("panda")  # 9 joints: the two fingers the suite locks at 0
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        mine, _ = _placements(robot.model, visual.geometry, q)
        theirs, _ = _placements(full.model, full.visual_model, np.concatenate([q, [0.0, 0.0]]))
        assert _worst(mine, theirs) < 1e-12
    assert visual.left_out == 0 and visual.geometry.ngeoms == 11


def test_the_rails_ur5_wears_the_plain_ur5s_meshes_on_its_links():
    """The rail robot has no meshes; example-robot-data's UR5 has. Relative to base_link they sit where the plain
    UR5 puts them (its 11-digit π/2 against the rail URDF's full-precision one: 1e-11)."""
    robot = load_robot("ur5-rail")
    visual = visual_model(robot)
    assert visual.source == ur5_visual_source() and visual.geometry.ngeoms == 7
    plain = example_robot_data.load("ur5")
    rng = np.random.default_rng(2)
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.q_lower, -np.pi), np.minimum(robot.q_upper, np.pi))
        mine, data = _placements(robot.model, visual.geometry, q)
        theirs, plain_data = _placements(plain.model, plain.visual_model, q[1:])
        base = data.oMf[robot.model.getFrameId("base_link")].homogeneous
        plain_base = plain_data.oMf[plain.model.getFrameId("base_link")].homogeneous
        relative = {n: np.linalg.solve(base, m) for n, m in mine.items()}
        plain_relative = {n: np.linalg.solve(plain_base, m) for n, m in theirs.items()}
        assert _worst(relative, plain_relative) < 1e-10


def test_the_iiwas_meshes_are_where_its_own_urdf_puts_them():
    robot = load_robot("iiwa")
    visual = visual_model(robot)
    urdf = robot.urdf_path
    raw = pin.buildModelFromUrdf(urdf)  # the URDF's 1.57079632679: the snapped joints differ by 5e-12
    raw_visual = pin.buildGeomFromUrdf(raw, urdf, pin.GeometryType.VISUAL, package_dirs=[str(Path(urdf).parent)])
    q = np.random.default_rng(3).uniform(robot.q_lower, robot.q_upper)
    mine, _ = _placements(robot.model, visual.geometry, q)
    theirs, _ = _placements(raw, raw_visual, q)
    assert _worst(mine, theirs) < 1e-10


TWO_LINKS = """<robot name="two">
<link name="base_link"><visual><origin xyz="0 0 0.05"/><geometry><box size="0.1 0.2 0.3"/></geometry></visual></link>
<link name="nowhere_link"><visual><geometry><sphere radius="0.05"/></geometry></visual></link>
<joint name="j" type="fixed"><parent link="base_link"/><child link="nowhere_link"/></joint></robot>"""


def test_a_geometry_without_a_frame_of_its_name_is_left_out_and_counted(tmp_path):
    """A file with a box on base_link (the rail robot's) and a sphere on nowhere_link (not the rail robot's)."""
    (tmp_path / "two.urdf").write_text(TWO_LINKS)
    robot = replace(load_robot("ur5-rail"), visual_source=str(tmp_path / "two.urdf"))
    visual = visual_model(robot)
    assert visual.left_out == 1 and [g.name for g in visual.geometry.geometryObjects] == ["base_link_0"]
    page = robot_visual(robot)
    assert page["left_out"] == 1 and page["meshes"] == []
    (box,) = page["geometries"]
    assert box["shape"] == {"type": "box", "size": pytest.approx([0.1, 0.2, 0.3])}
    base = robot.model.frames[robot.model.getFrameId("base_link")]
    assert box["joint"] == base.parentJoint
    expected = base.placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.05]))
    assert np.allclose(box["placement"]["p"], expected.translation, atol=1e-15)
    panda_urdf = load_robot("panda").urdf_path  # no frame in common: nothing to draw
    assert visual_model(replace(robot, visual_source=panda_urdf)) is None


def test_a_robot_without_meshes_has_no_visual_file():
    meshes = VisualMeshes()
    assert meshes.id_of(load_robot("planar3r")) is None and meshes.files == {}


@pytest.mark.parametrize("name", ["panda", "iiwa"])
def test_every_triangle_goes_to_the_page_and_every_vertex_within_its_bound(name):
    robot = load_robot(name)
    page = robot_visual(robot)
    visual = visual_model(robot)
    meshes = [g for g in visual.geometry.geometryObjects if hasattr(g.geometry, "num_tris")]
    assert len(page["meshes"]) == len(meshes)
    for g, packed in zip(meshes, page["meshes"]):
        vertices, triangles = mesh_arrays(g.geometry)
        assert len(vertices) == g.geometry.num_vertices and packed["triangles"] == g.geometry.num_tris
        kind = "<u4" if packed["index_bytes"] == 4 else "<u2"
        indices = np.frombuffer(base64.b64decode(packed["indices"]), dtype=kind).reshape(-1, 3)
        first = g.geometry.tri_indices(0)
        assert list(indices[0]) == [first[0], first[1], first[2]]
        assert np.array_equal(indices, triangles)
        lo, hi = np.array(packed["lo"]), np.array(packed["hi"])
        u = np.frombuffer(base64.b64decode(packed["positions"]), dtype="<u2").reshape(-1, 3)
        drawn = lo + u * (hi - lo) / QUANTA
        assert np.all(np.abs(drawn - vertices) <= (hi - lo) / (2 * QUANTA) + 1e-15)


def test_a_flat_mesh_packs_without_dividing_by_zero():
    vertices = np.array([[0.0, 0.0, 0.1], [1.0, 0.0, 0.1], [0.0, 2.0, 0.1]])
    packed = packed_mesh(vertices, np.array([[0, 1, 2]]))
    u = np.frombuffer(base64.b64decode(packed["positions"]), dtype="<u2").reshape(-1, 3)
    drawn = np.array(packed["lo"]) + u * (np.array(packed["hi"]) - np.array(packed["lo"])) / QUANTA
    assert np.allclose(drawn, vertices, atol=2e-5)


@pytest.mark.parametrize("text, words", [
    ('<robot name="b"><link name="base_link"><visual><geometry><mesh filename="missing.stl"/></geometry></visual>'
     '</link></robot>', "Mesh missing.stl could not be found"),
    ('<robot name="b"><link name="base_link"', "does not contain a valid URDF model"),
])
def test_a_visual_file_that_cannot_be_read_leaves_the_collision_geometry_and_says_why(tmp_path, text, words):
    """A missing mesh or a broken file: no visual file, one line naming the file and what Pinocchio said, and
    the replay model carries it (the site is still built)."""
    from redbench.reporting.explorer.replay_model import replay_model

    (tmp_path / "bad.urdf").write_text(text)
    problem = load_problem("ur5-rail-window")
    problem.robot = replace(problem.robot, visual_source=str(tmp_path / "bad.urdf"))
    meshes = VisualMeshes()
    drawn = replay_model(problem, meshes)
    assert drawn["visual"] is None and meshes.files == {} and drawn["joints"]
    assert drawn["visual_reason"].startswith(f"{tmp_path / 'bad.urdf'}: ") and words in drawn["visual_reason"]
    assert "\n" not in drawn["visual_reason"]
