"""Bad robots as a careless author writes them: a robot plugin that cannot be loaded or built, an inline robot
with no spare joint or a zero velocity limit, limits and margins outside physical sense. Each is one line naming
the plugin or file, the key and the valid options, exit 2, no traceback; a scene a method cannot run is a
skipped cell with its reason, never a crash."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.test_bad_input_cli import one_line_error
from tests.test_inline_robots import TWO_LINK_URDF, _scene

ROOT = Path(__file__).resolve().parent.parent
S1_TEXT = (ROOT / "robots" / "scenes" / "paper-s1.toml").read_text()

BROKEN_ROBOTS = '''
from redbench.robots.planar3r import build as build_3r


def raises():
    open("arm4_missing.urdf").read()


def bad_joint():
    robot = build_3r()
    robot.name, robot.manifolds = "bad-joint", {}
    robot.self_motion_joints = {"xy": ("elbow_typo",)}
    return robot


def bad_frame():
    robot = build_3r()
    robot.task_frame = "no_such_frame"
    return robot


NOT_CALLABLE = 3
'''
ENTRY_POINTS = {"raises": "broken_robots:raises", "missing-module": "no_such_module_here:build",
                "syntax": "broken_syntax:build", "missing-attr": "broken_robots:nothing",
                "bad-joint": "broken_robots:bad_joint", "bad-frame": "broken_robots:bad_frame",
                "not-callable": "broken_robots:NOT_CALLABLE", "panda": "broken_robots:bad_joint"}


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    """A folder holding a distribution with one broken robot plugin per entry point (put on PYTHONPATH)."""
    folder = tmp_path_factory.mktemp("broken_robots")
    (folder / "broken_robots.py").write_text(BROKEN_ROBOTS)
    (folder / "broken_syntax.py").write_text("def build(:\n    pass\n")
    dist = folder / "broken_robots-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-robots\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[redbench.robots]\n" + "".join(f"{k} = {v}\n" for k, v in
                                                                          ENTRY_POINTS.items()))
    return folder


def redbench(*args: str, cwd: Path | None = None, path: Path | None = None) -> subprocess.CompletedProcess:
    """The CLI in a fresh process (for what only a fresh process shows: the libraries' logging set once)."""
    env = {**os.environ, **({"PYTHONPATH": str(path)} if path else {})}
    return subprocess.run([sys.executable, "-m", "redbench.cli", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd, env=env)


@pytest.mark.parametrize("name, fragments", [
    ("raises", ["entry point broken_robots:raises", "broken-robots 0.1", "FileNotFoundError",
                "arm4_missing.urdf", "broken_robots.py:6"]),
    ("missing-module", ["no_such_module_here:build", "cannot be loaded", "ModuleNotFoundError"]),
    ("syntax", ["broken_syntax:build", "SyntaxError", "broken_syntax.py:1"]),
    ("missing-attr", ["broken_robots:nothing", "AttributeError", "nothing"]),
    ("not-callable", ["names a int, not a callable"]),
    ("bad-joint", ["self-motion joint 'elbow_typo' (xy) is not a joint", "joints: theta1, theta2, theta3"]),
    ("bad-frame", ["task frame 'no_such_frame' is not a frame"]),
])
def test_a_broken_robot_plugin_is_one_line_in_check_robot_and_when_a_scene_loads(tmp_path, plugin_path, name,
                                                                                fragments, cli):
    one_line_error(cli("check-robot", name, path=plugin_path), f"robot plugin {name!r}", *fragments)
    scene = tmp_path / "scene.toml"
    scene.write_text(S1_TEXT.replace('robot = "planar3r"', f'robot = "{name}"'))
    one_line_error(cli("show", str(scene), path=plugin_path), *fragments)
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["scene.toml"]\nmethods = ["gpm"]\n')
    one_line_error(cli("run", str(matrix), "--out", str(tmp_path / "out"), path=plugin_path),
                   "groups[0].scenes", *fragments)
    assert not (tmp_path / "out").exists()  # refused before a store is made: no cell stored as the method's failure


def test_a_plugin_robot_named_like_a_built_in_is_named_as_refused(plugin_path, cli):
    proc = cli("list", "robots", path=plugin_path)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("panda ")]
    assert len(lines) == 2 and any("refused" in line and "broken_robots:bad_joint" in line for line in lines)
    assert any(line.split()[1] == "built-in" for line in lines)


def test_an_inline_robot_with_no_spare_joint_is_shown_and_skipped_by_the_stepwise_method(tmp_path, cli):
    """The 3-joint arm on an xyz task: no self-motion; `show` says so, the stepwise cell is skipped with the
    reason (it crashed with KeyError), and `self_motion = { xyz = [] }` is accepted as the same thing."""
    (tmp_path / "arm.urdf").write_text(TWO_LINK_URDF)
    table = '[robot]\nname = "two-link"\nurdf = "arm.urdf"\ntask_frame = "hand"\ntask_spaces = ["xyz"]\n'
    for extra in ("", "self_motion = { xyz = [] }\n"):
        scene = _scene(tmp_path, table + extra)
        shown = cli("show", scene)
        assert shown.returncode == 0, shown.stderr
        assert "self-motion none: the xyz task leaves no joint free" in shown.stdout
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["scene.toml"]\nmethods = ["stepwise", "qp"]\n')
    proc = cli("run", str(matrix), "--out", str(tmp_path / "out"), "--executor", "inline")
    assert proc.returncode == 0, proc.stderr
    row = next(line for line in proc.stdout.splitlines() if line.strip().startswith("stepwise"))
    assert "skipped" in row and "needs a self-motion variable" in row
    assert "crashed" not in proc.stdout


@pytest.mark.parametrize("edit, fragments", [
    (lambda urdf: urdf.replace('velocity="2"', 'velocity="0"', 1),
     ["robot.urdf", "joint 'shoulder' has a velocity limit of 0", "> 0", "locked = { shoulder = VALUE }"]),
    (lambda urdf: urdf, ["limits.velocity", "joint 0 (shoulder): 3 is above the robot's 2"]),
])
def test_an_inline_robots_model_velocity_limits_are_its_published_ones(tmp_path, edit, fragments, cli):
    """A URDF velocity limit of 0 is refused (a joint held still); a scene's [limits] may only tighten the
    URDF's (2 rad/s here), as for a built-in robot."""
    (tmp_path / "arm.urdf").write_text(edit(TWO_LINK_URDF))
    table = ('[robot]\nname = "two-link"\nurdf = "arm.urdf"\ntask_frame = "hand"\ntask_spaces = ["xyz"]\n'
             'self_motion = { xyz = [] }\n')
    scene = Path(_scene(tmp_path, table))
    scene.write_text(scene.read_text() + "[limits]\nvelocity = [3.0, 1.0, 1.0]\n")
    one_line_error(cli("show", str(scene)), *fragments)


def test_an_inline_robots_limits_come_from_its_urdf():
    import redbench as rb

    problem = rb.load_problem(str(ROOT / "robots" / "scenes" / "xarm7-reach.toml"))
    assert problem.limits.velocity is not None and problem.limits.velocity.tolist() == [3.14] * 7  # the URDF's
    assert "model file" in problem.limits.sources["velocity"]


def test_a_urdf_path_that_is_a_folder_is_named_as_a_folder(tmp_path, cli):
    (tmp_path / "arm").mkdir()
    scene = _scene(tmp_path, '[robot]\nurdf = "arm"\ntask_frame = "hand"\n')
    one_line_error(cli("show", scene), "robot.urdf", "is a folder; name the URDF file in it")


def test_a_continuous_joint_counts_once_in_the_self_motion_error(tmp_path, cli):
    """Pinocchio gives a continuous joint nq = 2 (cos, sin) but one degree of freedom: the error counts
    degrees of freedom (4 joints, xyz: 1 free), not nq (5)."""
    urdf = TWO_LINK_URDF.replace('<joint name="wrist" type="revolute">', '<joint name="wrist" type="continuous">')
    urdf = urdf.replace('<link name="hand"/>', '<link name="hand"/><link name="tool"/>').replace(
        "</robot>", '<joint name="roll" type="revolute"><parent link="hand"/><child link="tool"/>'
                    '<axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="1"/></joint></robot>')
    (tmp_path / "arm.urdf").write_text(urdf)
    table = ('[robot]\nurdf = "arm.urdf"\ntask_frame = "tool"\n'
             'self_motion = { xyz = ["shoulder", "elbow"] }\n')
    one_line_error(cli("show", _scene(tmp_path, table, q0="[0.3, 0.6, -0.4, 0.0]")),
                   "self_motion.xyz", "2 joints given; a xyz task leaves 1 of the robot's 4 free")


@pytest.mark.parametrize("limits, fragments", [
    ("velocity = [1e-300, 1.0, 1.0]", ["limits.velocity[0]", "[0.001, 1000]", "1e-300"]),
    ("acceleration = [1.0, 1e9, 1.0]", ["limits.acceleration[1]", "[0.001, 100000]"]),
    ("jerk = [1.0, 1.0, -5.0]", ["limits.jerk[2]", "[0.001, 1e+07]"]),
])
def test_scene_limits_outside_physical_sense_are_refused_with_the_valid_range(tmp_path, limits, fragments, cli):
    scene = tmp_path / "s.toml"
    scene.write_text(S1_TEXT + f"\n[limits]\n{limits}\n")
    one_line_error(cli("show", str(scene)), str(scene), *fragments)


@pytest.mark.parametrize("value", ["1e9", "-0.001", "true"])
def test_a_practical_margin_outside_its_range_is_refused(tmp_path, value, cli):
    matrix = tmp_path / "m.toml"
    matrix.write_text(f'name = "m"\n[margins]\nmin_clearance_m = {value}\n[[groups]]\nscenes = ["paper-s1"]\n'
                      'methods = ["gpm"]\n')
    one_line_error(cli("run", str(matrix), "--out", str(tmp_path / "out"), "--executor", "inline"),
                   "margins.min_clearance_m", "[0, 0.1] (m)")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("key, value", [("name", "{ a = 1 }"), ("description", "[1, 2]")])
def test_a_scene_name_or_description_that_is_not_a_string_is_refused(tmp_path, key, value, cli):
    scene = tmp_path / "s.toml"
    lines = [line for line in S1_TEXT.splitlines() if not line.startswith(f"{key} ")]
    scene.write_text(textwrap.dedent(f"{key} = {value}\n" + "\n".join(lines) + "\n"))
    one_line_error(cli("show", str(scene)), f"key '{key}'", "expected a string")


def _keys(matrix) -> set[str]:
    from redbench.robots import inline, registry
    from redbench.running.matrix import load_matrix

    inline._BUILT.clear()  # a new process in real use: robots built afresh
    registry._cached.cache_clear()
    return {c.key for c in load_matrix(matrix).cells}


def test_editing_an_inline_robots_urdf_or_a_mesh_reruns_its_cells_and_an_unrelated_file_does_not(tmp_path):
    """The key covers the URDF and every mesh its capsules are fitted to; a file beside them it does not use
    leaves the keys as they were."""
    box = "<geometry><box size=\"0.04 0.04 0.4\"/></geometry>"
    mesh = "<geometry><mesh filename=\"upper.stl\"/></geometry>"
    (tmp_path / "arm.urdf").write_text(TWO_LINK_URDF.replace(box, mesh, 1))
    _write_stl_box(tmp_path / "upper.stl", 0.02)
    _scene(tmp_path, '[robot]\nurdf = "arm.urdf"\ntask_frame = "hand"\nself_motion = { xyz = [] }\n')
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["scene.toml"]\nmethods = ["gpm", "qp"]\n')
    before = _keys(matrix)
    (tmp_path / "notes.txt").write_text("unrelated")
    assert _keys(matrix) == before
    _write_stl_box(tmp_path / "upper.stl", 0.03)  # the mesh grows
    after_mesh = _keys(matrix)
    assert after_mesh.isdisjoint(before)
    (tmp_path / "arm.urdf").write_text(TWO_LINK_URDF.replace(box, mesh, 1).replace('xyz="0 0 0.4"', 'xyz="0 0 0.42"'))
    assert _keys(matrix).isdisjoint(after_mesh | before)


def _write_stl_box(path: Path, half: float) -> None:
    """An ASCII STL tetrahedron of size ``half`` (m) standing on z = 0, 0.4 m tall."""
    v = [(-half, -half, 0.0), (half, -half, 0.0), (0.0, half, 0.0), (0.0, 0.0, 0.4)]
    faces = [(0, 2, 1), (0, 1, 3), (1, 2, 3), (2, 0, 3)]
    lines = ["solid t"]
    for face in faces:
        lines += ["facet normal 0 0 0", "outer loop", *(f"vertex {v[i][0]} {v[i][1]} {v[i][2]}" for i in face),
                  "endloop", "endfacet"]
    path.write_text("\n".join([*lines, "endsolid t"]) + "\n")


def test_editing_a_robot_plugins_module_reruns_its_cells(tmp_path, monkeypatch):
    """A plugin found where the import system finds it (as an editable install is): its module's edit gives
    its cells new keys; the built-in robot's cells keep theirs."""
    (tmp_path / "my_edit_arm.py").write_text("from redbench.robots.planar3r import build as b\n\n\n"
                                             "def build():\n    r = b()\n    r.name = 'edit-3r'\n    return r\n")
    dist = tmp_path / "my_edit_arm-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-edit-arm\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[redbench.robots]\nedit-3r = my_edit_arm:build\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "scene.toml").write_text(S1_TEXT.replace('robot = "planar3r"', 'robot = "edit-3r"'))
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["scene.toml", "paper-s1"]\nmethods = ["gpm"]\n')
    try:
        first = _keys(matrix)
        (tmp_path / "my_edit_arm.py").write_text((tmp_path / "my_edit_arm.py").read_text() + "# edited\n")
        second = _keys(matrix)
    finally:
        sys.modules.pop("my_edit_arm", None)
    assert len(first & second) == 1  # paper-s1 on the built-in 3R keeps its key; the plugin's cell has a new one


def test_check_robot_takes_a_scene_file_with_an_inline_robot_and_a_family_instance(tmp_path, cli):
    """An inline robot had no command-line check: `check-robot SCENE` checks the robot a scene names (its FK
    against Pinocchio's reading of the same URDF or MJCF), as `check-robot FAMILY#i` does a family's."""
    from tests.test_inline_robots import TWO_LINK_MJCF

    (tmp_path / "arm.xml").write_text(TWO_LINK_MJCF)
    scene = _scene(tmp_path, '[robot]\nmjcf = "arm.xml"\ntask_frame = "tip"\nself_motion = { xyz = [] }\n')
    for target in (scene, "panda-clutter#3"):
        proc = cli("check-robot", target, "--samples", "10")
        assert proc.returncode == 0 and f"{target}: conforms" in proc.stdout, proc.stdout + proc.stderr
    one_line_error(cli("check-robot", "no-such-thing"), "not a robot", "nor a scene that loads")


def test_an_mjcf_robot_is_skipped_by_the_drake_peers_with_the_reason_and_tracked_by_the_others(tmp_path, cli):
    """Drake's peers read the robot's URDF: on a robot read from MJCF they crashed the run (Drake's URDF reader
    given MJCF text); now each is a skipped cell that says why, and pink, mink and the QP IK run."""
    pytest.importorskip("pydrake")
    from tests.test_inline_robots import TWO_LINK_MJCF

    (tmp_path / "arm.xml").write_text(TWO_LINK_MJCF)
    _scene(tmp_path, '[robot]\nname = "two-link"\nmjcf = "arm.xml"\ntask_frame = "tip"\nself_motion = { xyz = [] }\n')
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["scene.toml"]\n'
                      'methods = ["qp", "drake-diffik", "drake-diffik-collision", "drake-ik"]\n')
    proc = cli("run", str(matrix), "--out", str(tmp_path / "out"), "--executor", "inline")
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: line for line in proc.stdout.splitlines() if line.startswith("  ")}
    for peer in ("drake-diffik", "drake-diffik-collision", "drake-ik"):
        assert "skipped" in rows[peer] and "reads the robot's URDF" in rows[peer]
    assert rows["qp"].split()[1] == "ok"


def test_drakes_log_is_counted_per_cell_and_kept_off_the_terminal_unless_verbose(tmp_path):
    """Drake's URDF parser warns about the Jaco2's actuator elements: without --verbose not a line of it on the
    terminal, the count in the cell's diagnostics; with --verbose (REDBENCH_VERBOSE in the workers) they are
    printed."""
    pytest.importorskip("pydrake")
    import json
    import sqlite3

    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["jaco2-reach"]\n'
                      'methods = ["drake-diffik"]\n[groups.params.drake-diffik]\nsubstep = [1.0]\n')
    quiet = redbench("run", str(matrix), "--out", str(tmp_path / "quiet"))
    assert quiet.returncode == 0, quiet.stderr
    assert "WARNING" not in quiet.stderr and ":drake:" not in quiet.stderr
    with sqlite3.connect(tmp_path / "quiet" / "results.sqlite") as conn:
        (diagnostics,) = conn.execute("SELECT diagnostics FROM cells").fetchone()
    assert json.loads(diagnostics)["library_log_warnings"] >= 1
    # --verbose sets REDBENCH_VERBOSE for the workers: there a library's warning reaches the terminal
    probe = ("import logging; from redbench.running.library_logs import quiet_library_logs; quiet_library_logs(); "
             "logging.getLogger('drake').warning('a drake warning')")
    for verbose, shown in (("1", True), ("", False)):
        proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60,
                              env={**os.environ, "REDBENCH_VERBOSE": verbose})
        assert proc.returncode == 0 and ("a drake warning" in proc.stderr) == shown, (verbose, proc.stderr)
