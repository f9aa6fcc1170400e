"""A plugin defined here (a tiny damped-least-squares method) is discovered by path and by an
entry point, and runs through the same interface."""

import sys
import textwrap

import numpy as np

from redbench.cli import main
from redbench.method.registry import discover_methods, discover_sources, get_method, load_plugin_file, make_method
from redbench.problem.catalog import load_problem
from redbench.running.conformance import check_method
from redbench.running.simulate import simulate

PLUGIN = textwrap.dedent('''
    import numpy as np
    from redbench import Method, Param

    class DampedLeastSquares(Method):
        """q ← q + Jᵀ(JJᵀ + λ²I)⁻¹ e, e = target − x(q): one step per sample."""
        name = "tiny-dls"
        summary = "damped least squares (test plugin)"
        params = (Param("damping", float, 1e-3, "m", "λ", low=0.0),)

        def reset(self, problem, q0):
            self.problem, self.q = problem, np.array(q0, float)

        def step(self, target, t, dt):
            robot, space = self.problem.robot, self.problem.task_space
            J = robot.task_jacobian(self.q, space)
            e = np.asarray(target) - robot.task_value(self.q, space)
            lam2 = self.p["damping"] ** 2
            self.q = self.q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(len(e)), e)
            return self.q.copy()
''')


def test_plugin_by_path(tmp_path, capsys):
    path = tmp_path / "my_dls.py"
    path.write_text(PLUGIN)
    found = load_plugin_file(path)
    assert set(found) == {"tiny-dls"}
    problem = load_problem("paper-s2")
    trajectory = check_method(lambda: make_method("tiny-dls", problem, plugins=found), problem)
    errors = [np.linalg.norm(problem.robot.task_point(q) - x) for q, x in zip(trajectory.q, trajectory.samples.points)]
    assert max(errors) < 1e-3  # one Newton step per 3.5 mm sample
    assert main(["list", "methods", "--plugin", str(path)]) == 0
    assert "tiny-dls: damped least squares (test plugin)" in capsys.readouterr().out


def test_plugin_by_entry_point(tmp_path, monkeypatch):
    package = tmp_path / "tiny_dls_plugin.py"
    package.write_text(PLUGIN)
    dist = tmp_path / "tiny_dls_plugin-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tiny-dls-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[redbench.methods]\ntiny-dls = tiny_dls_plugin:DampedLeastSquares\n"
                                           "broken = tiny_dls_plugin:DoesNotExist\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    methods, unavailable = discover_methods()
    assert "tiny-dls" in methods and "stepwise" in methods
    assert "broken" in unavailable and "DoesNotExist" in unavailable["broken"]
    source = discover_sources()[0]["tiny-dls"]
    assert source.origin == "tiny-dls-plugin 0.1 (entry point tiny_dls_plugin:DampedLeastSquares)"
    assert source.version.startswith("tiny-dls-plugin==0.1 sha256:")  # keys its cells: a new version, new keys
    problem = load_problem("paper-s1")
    trajectory = simulate(problem, get_method("tiny-dls")(damping=1e-4))
    assert trajectory.q.shape == (11, 3)
    # a second distribution registering the same name: neither wins, the name is unavailable with both named
    other = tmp_path / "other_plugin-0.2.dist-info"
    other.mkdir()
    (other / "METADATA").write_text("Metadata-Version: 2.1\nName: other-plugin\nVersion: 0.2\n")
    (other / "entry_points.txt").write_text("[redbench.methods]\ntiny-dls = tiny_dls_plugin:DampedLeastSquares\n")
    methods, unavailable = discover_methods()
    assert "tiny-dls" not in methods
    assert "defined twice" in unavailable["tiny-dls"] and "other-plugin" in unavailable["tiny-dls"]
    assert "tiny-dls-plugin" in unavailable["tiny-dls"]
    sys.modules.pop("tiny_dls_plugin", None)
