"""`redbench perf`: every floor does its method's work (same trajectory), and the command prints
and writes its figures (the figures themselves are benchmark output, never asserted on)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import redbench
from redbench.method.registry import make_method
from redbench.perf.floors import floor_can_run, floor_for
from redbench.perf.timing import _floor_trajectory, with_spheres
from redbench.problem.scene import SCENES_DIR


@pytest.mark.parametrize("scene", ["paper-s1", "paper-timing", "window", "panda-spheres", "panda-pose",
                                   "ur5-rail-window"])
@pytest.mark.parametrize("method", ["stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp"])
def test_each_floor_follows_its_methods_trajectory(scene, method):
    problem = redbench.load_problem(scene)
    configured = make_method(method, problem)
    floor = floor_for(configured)
    if configured.cannot_run(problem) or floor is None or not floor_can_run(floor, problem):
        pytest.skip(f"no floor for {method} on {scene}")
    reference = redbench.simulate(problem, make_method(method, problem)).q
    np.testing.assert_allclose(_floor_trajectory(problem, floor, problem.samples), reference, rtol=0, atol=1e-9)


def test_far_spheres_leave_the_trajectory_alone(tmp_path):
    path = tmp_path / "many.toml"
    path.write_text(with_spheres((SCENES_DIR / "panda-spheres.toml").read_text(), 8))
    many, base = redbench.load_problem(path), redbench.load_problem("panda-spheres")
    assert len(many.scene.obstacles) == 8
    for method in ("gpm", "qp"):
        np.testing.assert_allclose(redbench.simulate(many, make_method(method, many)).q,
                                   redbench.simulate(base, make_method(method, base)).q, atol=1e-12)


def test_perf_command_prints_and_writes_json(tmp_path):
    out = tmp_path / "perf.json"
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "perf", "paper-s1", "--rounds", "1", "--json",
                           str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "stepwise / gpm:" in proc.stdout and "us/sample" in proc.stdout
    figures = json.loads(out.read_text())["scenes"][0]
    assert figures["scene"] == "paper-s1" and set(figures["floors"]) == {"stepwise", "gpm", "gpm-adaptive",
                                                                         "gpm-improved", "qp"}
    assert all(v > 0 for v in figures["ratios"].values())
