"""Bad scene input: each a clear error, a subclass of RedbenchError, before any method runs."""

from pathlib import Path

import pytest

from redbench.errors import InfeasibleProblemError, RedbenchError, SceneFileError, UnknownNameError
from redbench.problem.catalog import load_problem
from redbench.problem.scene import SCENES_DIR
from redbench.robots import load_robot

S1 = (SCENES_DIR / "paper-s1.toml").read_text()


def write(tmp_path: Path, text: str, name: str = "bad.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_unknown_scene_lists_the_known_ones():
    with pytest.raises(UnknownNameError) as err:
        load_problem("no-such-scene")
    assert "unknown scene 'no-such-scene'; known: " in str(err.value)
    assert "paper-s1" in str(err.value) and "window" in str(err.value)
    assert isinstance(err.value, RedbenchError)


def test_unknown_robot_names_file_key_and_known_robots(tmp_path):
    path = write(tmp_path, S1.replace('robot = "planar3r"', 'robot = "puma"'))
    with pytest.raises(SceneFileError) as err:
        load_problem(path)
    msg = str(err.value)
    assert str(path) in msg and "'robot'" in msg
    assert "unknown robot 'puma'; known: iiwa, panda, planar3r, ur5-rail, window-manipulator" in msg
    with pytest.raises(UnknownNameError, match="known: iiwa, panda, planar3r, ur5-rail, window-manipulator"):
        load_robot("puma")


@pytest.mark.parametrize("old, new, key, fragment", [
    ("diameter = 80", 'diameter = "big"', "obstacles[0].diameter", "expected a number"),
    ('shape = "circle"', 'shape = "torus"', "obstacles[0].shape",
     "'torus' is not one of: circle, sphere, cylinder, box, point"),
    ("parts = 10", "parts = 0", "path.parts", "expected an integer in [1, 100000]"),
    ('type = "line"', 'type = "spline"', "path.segments[0].type", "is not one of: line, arc"),
    ('unit = "mm"', 'unit = "inch"', "unit", "is not one of: m, mm, cm"),
    ("lambda = 45.0", "lambda = -1", "criterion.lambda", "must be > 0"),
    ("to = [146.6, 10]", "to = [146.6]", "path.segments[0].to", "expected a list of 2 numbers"),
    # a planar (xy) task's path lies in z = 0: a third coordinate is refused, not dropped (z = 500 tracked as 0.5 m)
    ("to = [146.6, 10]", "to = [146.6, 10, 500]", "path.segments[0].to", "expected a list of 2 numbers"),
    ('unit = "mm"', 'unit = "mm"\nreconstructed = "no"', "reconstructed", "expected true or false, got 'no'"),
    ("duration = 1.0", "duration = 1e-300", "path.duration", "below the shortest sample period 1e-06 s"),
    ('type = "line"\nto = [146.6, 10]', 'type = "arc"\ncentre = [186.60254037844388, 50.0]\nangle = 1.0',
     "path.segments[0].centre", "the arc's radius is"),
    ('q0 = ["pi/6", "pi/6", "pi/2"]', 'q0 = ["pi/6", "half", "pi/2"]', "q0", "expected a number or an angle"),
    ("[criterion]", "[criterio]", "criterio", "unknown key"),
    # every number finite and within its bound
    ("centre = [85, 60]", "centre = [nan, 60]", "obstacles[0].centre", "finite"),
    ("centre = [85, 60]", "centre = [85, inf]", "obstacles[0].centre", "finite"),
    ("k_p = 1.0", "k_p = inf", "criterion.k_p", "finite"),
    ("lambda = 45.0", "lambda = nan", "criterion.lambda", "finite"),
    ("duration = 1.0", "duration = nan", "path.duration", "finite"),
    ("centre = [85, 60]", "centre = [85, 1e9]", "obstacles[0].centre", "within ±100000"),
    ("parts = 10", "parts = 10000000", "path.parts", "integer in [1, 100000]"),
    ('q0 = ["pi/6", "pi/6", "pi/2"]', 'q0 = ["pi/0", "pi/6", "pi/2"]', "q0", "divides by zero"),
    ('q0 = ["pi/6", "pi/6", "pi/2"]', 'q0 = [1e300, "pi/6", "pi/2"]', "q0", "within ±100"),
])
def test_malformed_scene_names_file_and_key(tmp_path, old, new, key, fragment):
    assert old in S1
    path = write(tmp_path, S1.replace(old, new))
    with pytest.raises(SceneFileError) as err:
        load_problem(path)
    assert err.value.key == key
    assert str(path) in str(err.value) and f"key {key!r}" in str(err.value) and fragment in str(err.value)


def test_missing_key_and_invalid_toml(tmp_path):
    path = write(tmp_path, S1.replace("duration = 1.0\n", ""))
    with pytest.raises(SceneFileError, match=r"key 'path.duration': missing"):
        load_problem(path)
    path = write(tmp_path, "robot = [", "broken.toml")
    with pytest.raises(SceneFileError, match=r"broken.toml: not valid TOML"):
        load_problem(path)


def test_q0_outside_joint_limits(tmp_path):
    path = write(tmp_path, S1.replace('q0 = ["pi/6", "pi/6", "pi/2"]', 'q0 = ["pi/6", 3.5, "pi/2"]'))
    with pytest.raises(InfeasibleProblemError, match=r"q0\[1\] \(theta2\) = 3.5 is outside the joint limits"):
        load_problem(path)


def test_wrong_number_of_joints(tmp_path):
    path = write(tmp_path, S1.replace('q0 = ["pi/6", "pi/6", "pi/2"]', "q0 = [0.1, 0.2]"))
    with pytest.raises(SceneFileError, match="has 3 joints, q0 has 2"):
        load_problem(path)


def test_path_out_of_reach(tmp_path):
    path = write(tmp_path, S1.replace("to = [146.6, 10]", "to = [400, 10]"))
    with pytest.raises(InfeasibleProblemError, match="the path leaves the reach of robot 'planar3r'"):
        load_problem(path)


def test_obstacle_overlapping_robot_at_q0(tmp_path):
    path = write(tmp_path, S1.replace("diameter = 80", "diameter = 90"))
    expected = r"obstacle 'C' overlaps robot geometry 'link[123]' at q0 \(signed distance -"
    with pytest.raises(InfeasibleProblemError, match=expected):
        load_problem(path)


def test_every_error_is_a_redbench_error():
    for cls in (InfeasibleProblemError, SceneFileError, UnknownNameError):
        assert issubclass(cls, RedbenchError)
