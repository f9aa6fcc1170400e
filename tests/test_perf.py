"""`redbench perf`: every floor does its method's work (same trajectory), and the command prints
and writes its figures (the figures themselves are benchmark output, never asserted on)."""

import json
import subprocess
import sys

import numpy as np
import pytest

import redbench
from redbench.method.registry import make_method
from redbench.perf.floors import floor_cannot_run, floor_for, floor_trajectory
from redbench.perf.plain import lean_inputs
from redbench.perf.timing import with_spheres
from redbench.problem.scene import SCENES_DIR


@pytest.mark.parametrize("scene", ["paper-s1", "paper-timing", "window", "panda-spheres", "panda-pose",
                                   "panda-shelf", "ur5-rail-window"])
@pytest.mark.parametrize("method", ["stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp"])
def test_each_floor_follows_its_methods_trajectory(scene, method):
    """Every built-in, as ``redbench perf`` times it (the QP IK with its fixed sub-steps), has a floor on the five
    perf scenes (the window's stepwise has no lean closed form)."""
    from redbench.perf.timing import TIMED_PARAMS

    problem = redbench.load_problem(scene)
    configured = make_method(method, problem, **TIMED_PARAMS.get(method, {}))
    floor = floor_for(configured)
    inputs = lean_inputs(problem)
    reason = floor_cannot_run(floor, problem, inputs)
    if scene == "window" and method == "stepwise":
        assert reason == "no lean closed form of 'window-manipulator''s manifold"
        return
    assert reason is None
    reference = redbench.simulate(problem, make_method(method, problem, **TIMED_PARAMS.get(method, {}))).q
    np.testing.assert_allclose(floor_trajectory(inputs, floor), reference, rtol=0, atol=1e-9)


LEAN_MAY_IMPORT = {"__future__", "ctypes", "math", "dataclasses", "typing", "numpy", "pinocchio", "coal", "qpsolvers",
                   "daqp"}


def test_lean_floors_import_only_the_libraries():
    """A floor calls nothing of the suite: every module of ``perf/lean`` imports only the libraries (and its
    own folder), so its time holds no framework overhead."""
    import ast
    from pathlib import Path

    folder = Path(redbench.__file__).parent / "perf" / "lean"
    for path in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([node.module] if isinstance(node, ast.ImportFrom) else
                     [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            for name in names:
                assert name.split(".")[0] in LEAN_MAY_IMPORT or name.startswith("redbench.perf.lean."), \
                    f"{path.name} imports {name}"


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
    assert figures["methods"]["stepwise"]["cpu_median_us"] > 0 and "stepwise / floor (cpu)" in figures["ratios"]
    assert json.loads(out.read_text())["code_version"]


def test_a_floor_whose_trajectory_is_not_finite_is_not_timed(monkeypatch):
    """The same-work check must refuse a NaN gap (``gap > tol`` would let it through: NaN compares false)."""
    from redbench.perf import timing

    real = timing.floor_trajectory
    monkeypatch.setattr(timing, "floor_trajectory", lambda inputs, floor: real(inputs, floor) * np.nan)
    figures = timing.measure_scene("paper-s1", methods=("stepwise",), rounds=1)
    assert "differs from the method by nan" in figures.floor_notes["stepwise"]
    assert "stepwise" not in figures.floors
