"""A plugin's key covers all of its code, a plugin never switches a built-in off, and a plugin that cannot
load is refused before any cell runs."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from redbench.cli import main
from redbench.errors import MatrixFileError
from redbench.method.registry import REFUSED, discover_sources, method_sources
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from tests.test_bad_input_cli import one_line_error

METHOD = textwrap.dedent('''
    import numpy as np
    from redbench import PERIOD_PARAM, VelocityMethod, task_difference
    from {helper} import GAIN


    class Scaled(VelocityMethod):
        """q̇ = GAIN J⁺ ẋ: the helper's gain decides the trajectory."""
        name = "{name}"
        summary = "a plugin whose helper module sets its gain (test)"
        params = (PERIOD_PARAM,)

        def step(self, target, t, dt):
            J = self.robot.task_jacobian(self.q, self.problem.task_space, self.data)
            xdot = task_difference(self.problem, self.previous_target, target) / dt
            self.q = self.q + GAIN * np.linalg.pinv(J) @ xdot * dt
            self.previous_target = target
            return self.q.copy()
''')


def _matrix(tmp_path, method: str, plugin: str = "") -> str:
    path = tmp_path / "m.toml"
    plugins = f'plugins = ["{plugin}"]\n' if plugin else ""
    path.write_text(f'name = "m"\ntiming_repeats = 0\n{plugins}[[groups]]\nscenes = ["paper-s1"]\n'
                    f'methods = ["{method}"]\n')
    return str(path)


def test_a_file_plugins_key_covers_the_local_modules_it_imports(tmp_path):
    """Editing the helper module a --plugin file imports reruns its cells; editing a file it does not import,
    beside it, keeps them."""
    (tmp_path / "gain_helper.py").write_text("GAIN = 1.0\n")
    (tmp_path / "unrelated.py").write_text("X = 1\n")
    (tmp_path / "scaled.py").write_text(METHOD.format(helper="gain_helper", name="scaled-file"))
    matrix = _matrix(tmp_path, "scaled-file", "scaled.py")
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 1
    (tmp_path / "unrelated.py").write_text("X = 2\n")
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 0
    (tmp_path / "gain_helper.py").write_text("GAIN = 0.5\n")
    sys.modules.pop("gain_helper", None)
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 1


def test_a_file_plugins_key_covers_a_helper_inside_a_sub_package(tmp_path):
    """A helper two folders down (``helpers/gains/value.py``, imported as a package) is covered too: editing
    it reruns the plugin's cells."""
    package = tmp_path / "helpers" / "gains"
    package.mkdir(parents=True)
    (tmp_path / "helpers" / "__init__.py").write_text("")
    (package / "__init__.py").write_text("")
    (package / "value.py").write_text("GAIN = 1.0\n")
    (tmp_path / "scaled_sub.py").write_text(METHOD.format(helper="helpers.gains.value", name="scaled-sub"))
    matrix = _matrix(tmp_path, "scaled-sub", "scaled_sub.py")
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 1
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 0
    (package / "value.py").write_text("GAIN = 0.5\n")
    for name in ("helpers.gains.value", "helpers.gains", "helpers"):
        sys.modules.pop(name, None)
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 1


def _install(tmp_path, monkeypatch, dist: str, entry: str, record: list[str] = ()) -> None:
    info = tmp_path / f"{dist}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[redbench.methods]\n{entry}\n")
    if record:
        (info / "RECORD").write_text("".join(f"{f},,\n" for f in record))
    monkeypatch.syspath_prepend(str(tmp_path))


def test_an_installed_plugins_key_covers_its_package_and_every_installed_file(tmp_path, monkeypatch):
    """The version keying an installed plugin's cells changes when a helper module of its package changes
    (no RECORD: the package's tree) and when a top-level module its RECORD lists changes; the same files
    give the same version."""
    package = tmp_path / "scaledpkg"
    package.mkdir()
    (package / "__init__.py").write_text("from scaledpkg.core import Scaled\n")
    (package / "core.py").write_text(METHOD.format(helper="scaledpkg.gain", name="scaled-installed"))
    (package / "gain.py").write_text("GAIN = 1.0\n")
    (tmp_path / "scaled_data.py").write_text("TABLE = 1\n")
    _install(tmp_path, monkeypatch, "scaled-plugin", "scaled-installed = scaledpkg:Scaled",
             record=["scaledpkg/__init__.py", "scaledpkg/core.py", "scaledpkg/gain.py", "scaled_data.py"])
    first = discover_sources()[0]["scaled-installed"].version
    assert first.startswith("scaled-plugin==0.1 sha256:") and first == discover_sources()[0]["scaled-installed"].version
    (package / "gain.py").write_text("GAIN = 0.5\n")
    second = discover_sources()[0]["scaled-installed"].version
    assert second != first
    (tmp_path / "scaled_data.py").write_text("TABLE = 2\n")
    assert discover_sources()[0]["scaled-installed"].version not in (first, second)
    for name in ("scaledpkg", "scaledpkg.core", "scaledpkg.gain"):
        sys.modules.pop(name, None)


def test_a_plugin_named_like_a_built_in_is_refused_and_the_built_in_stays(tmp_path, monkeypatch, capsys):
    (tmp_path / "shadow.py").write_text(METHOD.format(helper="shadow_gain", name="gpm"))
    (tmp_path / "shadow_gain.py").write_text("GAIN = 1.0\n")
    _install(tmp_path, monkeypatch, "shadow-plugin", "gpm = shadow:Scaled")
    sources, unavailable = method_sources()
    assert sources["gpm"].origin == "built-in" and "gpm" not in unavailable
    assert list(REFUSED) == ["gpm from shadow-plugin"]
    assert "shadow-plugin (entry point shadow:Scaled)" in REFUSED["gpm from shadow-plugin"]
    assert "the name of a built-in method" in REFUSED["gpm from shadow-plugin"]
    matrix = load_matrix(_matrix(tmp_path, "gpm"))
    assert matrix.cells[0].method_origin == "built-in"
    assert main(["list", "methods"]) == 0
    out = capsys.readouterr().out
    assert "gpm from shadow-plugin  (refused: shadow-plugin (entry point shadow:Scaled)" in out
    assert "gpm: gradient projection" in out and "[built-in]" in out


def test_an_installed_plugin_that_cannot_load_is_refused_before_any_cell(tmp_path, monkeypatch):
    (tmp_path / "broken_plugin.py").write_text("raise ImportError('needs a library that is not installed')\n")
    _install(tmp_path, monkeypatch, "broken-plugin", "broken-method = broken_plugin:Method")
    with pytest.raises(MatrixFileError) as err:
        load_matrix(_matrix(tmp_path, "broken-method"))
    assert err.value.key == "groups[0].methods" and "cannot be loaded: ImportError" in str(err.value)
    result = subprocess.run([sys.executable, "-m", "redbench.cli", "run", _matrix(tmp_path, "broken-method"),
                             "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "PYTHONPATH": str(tmp_path)})
    one_line_error(result, "groups[0].methods", "broken-method", "cannot be loaded")
    assert not (tmp_path / "out" / "results.sqlite").exists()
