"""The public API as a plugin author meets it: the README's example method runs through
``redbench run`` from a temporary folder, the example package registers it by entry point, and
the wheel installs one import root only."""

import ast
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import redbench

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
EXAMPLE = ROOT / "examples" / "custom-method"
REDBENCH = Path(sys.executable).parent / "redbench"  # the console script of this environment


def readme_block(language: str) -> str:
    """The first ``language`` code block of the README's "Writing a method" section."""
    section = README[README.index("### Writing a method"):]
    return re.search(rf"```{language}\n(.*?)```", section, re.S).group(1)


def run_redbench(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(REDBENCH), *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    return proc


def stored_cells(out: Path) -> list[dict]:
    with sqlite3.connect(out / "results.sqlite") as conn:
        rows = conn.execute("SELECT scene, method, params, status, metrics FROM cells").fetchall()
    return [dict(zip(("scene", "method", "params", "status"), r[:4]), metrics=json.loads(r[4] or "{}")) for r in rows]


def test_readme_example_uses_only_public_names():
    tree = ast.parse(readme_block("python"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("redbench"):
            assert node.module == "redbench", node.module
            assert {a.name for a in node.names} <= set(redbench.__all__)
        if isinstance(node, ast.Import):
            assert not any(a.name.startswith("redbench.") for a in node.names)


def test_readme_example_is_the_example_package():
    assert readme_block("python") == (EXAMPLE / "redbench_example_dls.py").read_text()


def test_readme_example_runs_through_redbench_run(tmp_path):
    (tmp_path / "my_method.py").write_text(readme_block("python"))
    (tmp_path / "my_matrix.toml").write_text(readme_block("toml"))
    listed = run_redbench("list", "methods", "--plugin", "my_method.py", cwd=tmp_path).stdout
    assert "example-dls: damped least squares" in listed and "period = None s" in listed
    run_redbench("run", "my_matrix.toml", "--plugin", "my_method.py", "--out", "results/mine", cwd=tmp_path)
    cells = stored_cells(tmp_path / "results" / "mine")
    assert sorted((c["scene"], c["method"], c["params"]) for c in cells) == [
        ("paper-s1", "example-dls", '{"feedback":10.0}'), ("paper-s1", "example-dls", '{"feedback":5.0}'),
        ("paper-s1", "gpm", "{}"),
        ("paper-s2", "example-dls", '{"feedback":10.0}'), ("paper-s2", "example-dls", '{"feedback":5.0}'),
        ("paper-s2", "gpm", "{}")]
    assert all(c["status"] == "ok" for c in cells)
    # measured by the harness: feedback keeps DLS on the path (a step is 3.5-5.7 mm on these scenes)
    for c in cells:
        if c["method"] == "example-dls":
            assert 0 < c["metrics"]["max_tracking_error_m"] < 2e-3, c
    run_redbench("report", "results/mine", cwd=tmp_path)
    assert "example-dls" in (tmp_path / "results" / "mine" / "report.md").read_text()


def test_readme_example_passes_the_conformance_kit(tmp_path):
    (tmp_path / "my_method.py").write_text(readme_block("python"))
    cls = redbench.load_plugin_file(tmp_path / "my_method.py")["example-dls"]
    problem = redbench.load_problem("paper-s2")
    trajectory = redbench.check_method(lambda: cls(feedback=10.0), problem)
    errors = [np.linalg.norm(problem.robot.task_point(q) - x) for q, x in zip(trajectory.q, trajectory.samples.points)]
    assert max(errors) < 1e-3


def _pip(*args: str, cwd: Path) -> None:
    cmd = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q", *args]
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]


@pytest.mark.slow
def test_example_package_registers_its_method_by_entry_point(tmp_path):
    source = tmp_path / "src"
    shutil.copytree(EXAMPLE, source)
    target = tmp_path / "site"
    _pip("install", "--no-deps", "--no-build-isolation", "--target", str(target), str(source), cwd=tmp_path)
    env = {**os.environ, "PYTHONPATH": str(target)}
    listed = run_redbench("list", "methods", cwd=tmp_path, env=env).stdout
    assert "example-dls: damped least squares" in listed
    (tmp_path / "m.toml").write_text('name = "pkg"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s2"]\n'
                                     'methods = ["example-dls"]\n')
    run_redbench("run", "m.toml", "--out", "out", cwd=tmp_path, env=env)
    (cell,) = stored_cells(tmp_path / "out")
    assert cell["status"] == "ok" and cell["metrics"]["max_tracking_error_m"] < 1e-3
    # without the package the name is unknown
    proc = subprocess.run([str(REDBENCH), "run", "m.toml", "--out", "out2"], cwd=tmp_path, capture_output=True,
                          text=True)
    assert proc.returncode == 2 and "unknown method 'example-dls'" in proc.stderr


@pytest.mark.slow
def test_wheel_installs_one_import_root_only(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source)
    for folder in ("bench", "methods", "robots"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__"))
    _pip("wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp_path / "dist"), str(source), cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("redbench-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert {n.split("/")[0] for n in names} == {"redbench", wheel.name.split("-py")[0] + ".dist-info"}
    for data in ("redbench/robots/scenes/paper-s1.toml", "redbench/robots/urdf/planar3r.urdf",
                 "redbench/matrices/paper.toml", "redbench/methods/stepwise.py", "redbench/running/runner.py",
                 "redbench/methods/peers/pink.py", "redbench/robots/families/planar3r-near-path.toml"):
        assert data in names
    entry_points = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert "redbench = redbench.cli:main" in entry_points
    assert "stepwise = redbench.methods.stepwise:StepwiseSelfMotion" in entry_points
    # installed from the wheel: the same code version as this checkout, scenes and matrices found
    target = tmp_path / "site"
    _pip("install", "--no-deps", "--target", str(target), str(wheel), cwd=tmp_path)
    probe = ("import redbench, redbench.running.version as v, redbench.running.matrix as m;"
             "print(redbench.__file__); print(v.code_version());"
             "print(len(redbench.load_problem('paper-s1').samples)); print(len(m.load_matrix('paper').cells))")
    out = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(target)}, check=True).stdout.split()
    from redbench.running.matrix import load_matrix
    from redbench.running.version import code_version

    assert out[0].startswith(str(target))
    assert out[1:] == [code_version(), "11", str(len(load_matrix("paper").cells))]
