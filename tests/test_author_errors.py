"""A method author's bug looks like the author's bug: an exception raised in a plugin's own code is a crashed
cell whose message ends at the author's file:line (not a "failed" cell, the method's declared outcome); a bad
``Param`` default is refused where the class is defined; a helper imported inside ``step()`` is found and keys
the cells; the conformance kit and ``make_method`` work for a class loaded from any folder."""

import subprocess
import sys
from pathlib import Path

import pytest

import redbench
from redbench.errors import ParameterError

BUGGY = '''import numpy as np

from redbench import Method, Param


class Buggy(Method):
    name = "buggy"
    params = (Param("k", float, 0.1, "", "gain", low=0.0),)

    def reset(self, problem, q0):
        self.q = np.array(q0, float)

    def step(self, target, t, dt):
        from helper import combine

        return combine(self.q, np.ones(len(self.q) + 1))
'''
HELPER = "import numpy as np\n\n\ndef combine(a, b):\n    return np.dot(a, b)\n"
STEADY = '''import numpy as np

from redbench import Method


class Steady(Method):
    """Moves every joint 1e-4 rad per step (deterministic; tracks nothing, which the kit's loose default
    tracking tolerance does not test here)."""

    name = "steady-from-afar"

    def reset(self, problem, q0):
        from steady_helper import nudge

        self.q, self.nudge = np.array(q0, float), nudge

    def step(self, target, t, dt):
        self.q = self.q + self.nudge(len(self.q))
        return self.q.copy()
'''


def _plugin_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "plugin"
    folder.mkdir()
    (folder / "my_method.py").write_text(BUGGY)
    (folder / "helper.py").write_text(HELPER)
    (folder / "m.toml").write_text('name = "ap"\nplugins = ["my_method.py"]\n[[groups]]\nscenes = ["paper-s1"]\n'
                                   'methods = ["buggy", "gpm"]\n')
    return folder


def test_an_exception_in_plugin_code_is_a_crashed_cell_at_the_authors_line(tmp_path):
    """The numpy shape bug in the helper (line 5) called from step (line 16): a crashed cell that names both
    lines, the run's exit 1 and a line counting the cells a plugin's own code crashed."""
    folder = _plugin_folder(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "run", "m.toml", "--out", "out"], cwd=folder,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    assert "1 by an exception in a plugin's own code" in proc.stderr
    row = next(line for line in proc.stdout.splitlines() if line.strip().startswith("buggy"))
    assert "crashed" in row and "ValueError: shapes (3,) and (4,) not aligned" in row
    assert "my_method.py:16 in step; helper.py:5 in combine" in row
    gpm = next(line for line in proc.stdout.splitlines() if line.strip().startswith("gpm"))
    assert gpm.split()[1] == "ok"  # a built-in's cell beside it is untouched
    # the terminal table's collided column: paper-s1's GPM run dips below zero clearance (-3.8 mm): 1 of 1 cells
    assert float(gpm.split()[3]) < 0 and gpm.split()[4] == "1/1"


def test_a_helper_imported_inside_step_keys_the_cells(tmp_path):
    """Read from the plugin's source, not from what was imported so far: an edit to the helper that only
    step() imports gives the plugin's cells new keys; an unrelated file beside it does not."""
    from redbench.running.matrix import load_matrix

    folder = _plugin_folder(tmp_path)
    keys = lambda: {c.key for c in load_matrix(folder / "m.toml").cells if c.method == "buggy"}  # noqa: E731
    before = keys()
    (folder / "unrelated.py").write_text("X = 1\n")
    assert keys() == before
    (folder / "helper.py").write_text(HELPER + "# edited\n")
    assert keys().isdisjoint(before)


def test_a_bad_param_default_is_refused_where_the_class_is_defined():
    with pytest.raises(ParameterError, match=r"class BadDefault .*the default of parameter 'k' fails its own "
                                             r"declaration: .*-1.0 is outside \[0.0, None\]"):
        class BadDefault(redbench.Method):
            name = "bad-default"
            params = (redbench.Param("k", float, -1.0, "", "gain", low=0.0),)

            def reset(self, problem, q0):
                pass

            def step(self, target, t, dt):
                pass


def test_a_class_loaded_from_another_folder_passes_the_kit_and_make_method_finds_it(tmp_path):
    """Loaded by path from a folder that is not on sys.path, with a helper beside it: ``make_method`` finds it
    without ``plugins=``, and the kit's fresh-process run imports it as ``load_plugin_file`` did."""
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    (folder / "steady.py").write_text(STEADY)
    (folder / "steady_helper.py").write_text("import numpy as np\n\n\ndef nudge(n):\n    return np.full(n, 1e-4)\n")
    redbench.load_plugin_file(folder / "steady.py")
    problem = redbench.load_problem("paper-s1")
    method = redbench.make_method("steady-from-afar", problem)
    assert type(method).__name__ == "Steady"
    trajectory = redbench.check_method(lambda: redbench.make_method("steady-from-afar"), problem,
                                       tracking_tolerance=10.0)
    assert trajectory.q.shape[1] == 3


def test_check_method_everywhere_takes_one_configuration_per_scene():
    """``make(problem)``: the scene's own ``[methods.NAME]`` gains (mm scenes and m scenes differ), here the
    GPM's; every scene it can run is checked with the configuration made for it."""
    seen = {}

    def make(problem):
        method = redbench.make_method("gpm", problem)
        seen[problem.name] = method.p["k"]
        return method

    done = redbench.check_method_everywhere(make, fresh_process=False)
    assert set(done) == set(seen)
    assert len(set(seen.values())) > 1  # per-scene gains, not one for all
    assert seen["paper-s1"] == redbench.load_problem("paper-s1").method_defaults("gpm").get("k", seen["paper-s1"])


def test_list_methods_prints_a_plugin_path_relative_to_the_working_folder(tmp_path):
    folder = _plugin_folder(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "list", "methods", "--plugin", "my_method.py"],
                          cwd=folder, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "buggy:   [file my_method.py]" in proc.stdout and str(folder) not in proc.stdout
