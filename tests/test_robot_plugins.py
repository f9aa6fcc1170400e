"""Robot plugins (entry-point group ``redbench.robots``) and the robot conformance check."""

import sys

import numpy as np

import redbench
from redbench.robots import load_robot
from redbench.robots.conformance import check_robot
from redbench.robots.registry import plugin_robots, robot_names

PLUGIN = '''
import numpy as np
from redbench.robots.planar3r import build as build_3r
from redbench.robots.base import ManifoldPoint


def build():
    robot = build_3r()
    robot.name = "my-3r"
    return robot


class _Shifted:
    """A wrong manifold: the 3R's, with θ2 off by 1 mrad."""

    def __init__(self, inner):
        self.inner, self.self_motion, self.branches = inner, inner.self_motion, inner.branches

    def configuration(self, target, theta_s, branch, near=None):
        point = self.inner.configuration(target, theta_s, branch, near)
        return point if not point.feasible else ManifoldPoint(point.q + np.array([0.0, 1e-3, 0.0]), True)

    def branch_of(self, q):
        return self.inner.branch_of(q)


def build_wrong():
    robot = build()
    robot.name = "wrong-3r"
    robot.manifolds = {"xy": _Shifted(robot.manifolds["xy"])}
    return robot
'''


def _install(tmp_path, monkeypatch):
    (tmp_path / "my_arm_plugin.py").write_text(PLUGIN)
    dist = tmp_path / "my_arm_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-arm-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[redbench.robots]\nmy-3r = my_arm_plugin:build\n"
                                           "wrong-3r = my_arm_plugin:build_wrong\npanda = my_arm_plugin:build\n")
    monkeypatch.syspath_prepend(str(tmp_path))


def test_a_robot_plugin_is_found_by_its_entry_point_and_a_scene_names_it(tmp_path, monkeypatch):
    _install(tmp_path, monkeypatch)
    try:
        assert plugin_robots() == {"my-3r": "my_arm_plugin:build", "wrong-3r": "my_arm_plugin:build_wrong"}
        assert {"my-3r", "wrong-3r", "panda", "planar3r"} <= set(robot_names())
        assert load_robot("panda").nq == 7  # a plugin never replaces a built-in
        robot = load_robot("my-3r")
        assert robot.name == "my-3r" and robot.nq == 3
        scene = tmp_path / "scene.toml"
        text = (redbench.load_problem("paper-s1").scene.path.read_text()
                .replace('robot = "planar3r"', 'robot = "my-3r"'))
        scene.write_text(text)
        problem = redbench.load_problem(scene)
        assert problem.robot.name == "my-3r"
        np.testing.assert_allclose(problem.q0, redbench.load_problem("paper-s1").q0)
    finally:
        sys.modules.pop("my_arm_plugin", None)


def test_the_conformance_check_passes_the_built_ins_and_catches_a_wrong_manifold(tmp_path, monkeypatch):
    for name in ("planar3r", "window-manipulator", "panda", "ur5-rail"):
        assert check_robot(load_robot(name), samples=100) == [], name
    _install(tmp_path, monkeypatch)
    try:
        assert check_robot(load_robot("my-3r"), samples=100) == []
        problems = check_robot(load_robot("wrong-3r"), samples=100)
        assert any("miss their target" in p for p in problems), problems
        broken = load_robot("my-3r")
        broken.task_frame = "no-such-frame"
        broken.self_motion_joints = {"xy": ()}
        problems = check_robot(broken)
        assert any("no-such-frame" in p for p in problems) and any("the task leaves 1" in p for p in problems)
    finally:
        sys.modules.pop("my_arm_plugin", None)


def test_the_cli_lists_and_checks_a_plugin_robot_and_keys_its_cells_by_its_code(tmp_path, monkeypatch, capsys):
    from redbench.cli import main
    from redbench.problem.fingerprint import problem_fingerprint

    _install(tmp_path, monkeypatch)
    try:
        assert main(["list", "robots"]) == 0
        assert "my-3r                  robot plugin (my_arm_plugin:build)" in capsys.readouterr().out
        assert main(["check-robot", "my-3r", "--samples", "50"]) == 0
        assert "my-3r: conforms" in capsys.readouterr().out
        assert main(["check-robot", "wrong-3r", "--samples", "50"]) == 1
        assert "wrong-3r: xy manifold:" in capsys.readouterr().out
        robot = load_robot("my-3r")
        assert robot.origin.startswith("my-arm-plugin 0.1 (entry point my_arm_plugin:build) sha256:")
        scene = tmp_path / "scene.toml"
        scene.write_text(redbench.load_problem("paper-s1").scene.path.read_text()
                         .replace('robot = "planar3r"', 'robot = "my-3r"'))
        mine = problem_fingerprint(redbench.load_problem(scene))["robot kinematics"]
        assert mine != problem_fingerprint(redbench.load_problem("paper-s1"))["robot kinematics"]
    finally:
        sys.modules.pop("my_arm_plugin", None)
