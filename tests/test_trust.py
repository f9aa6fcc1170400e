"""Numbers that are never silently wrong: non-finite input and output, stale cells, methods that
change what they were handed, name clashes, and the reach check at its boundary."""

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from redbench.errors import InfeasibleProblemError, RedbenchError, SceneFileError
from redbench.problem.catalog import load_problem
from redbench.problem.scene import SCENES_DIR
from redbench.reporting.compare import compare
from redbench.running.matrix import load_matrix
from redbench.running.metrics import TIMING_COLUMNS
from redbench.running.runner import run_matrix
from redbench.running.store import Store
from tests.handcalc import fk_3r_joints
from tests.synthetic import make_series, write_store

PLUGINS = Path(__file__).parent / "plugins" / "misbehaving.py"
S1 = (SCENES_DIR / "paper-s1.toml").read_text()


def scene_file(tmp_path, old: str, new: str, name: str = "s.toml") -> Path:
    assert old in S1, old
    path = tmp_path / name
    path.write_text(S1.replace(old, new))
    return path


def test_non_finite_arc_angle_is_refused(tmp_path):
    text = (SCENES_DIR / "window.toml").read_text()
    assert "angle = " in text
    path = tmp_path / "w.toml"
    path.write_text(text.replace("angle = ", "angle = nan #", 1))
    with pytest.raises(SceneFileError, match="finite"):
        load_problem(path)


def run_plugin_matrix(tmp_path, methods: list[str], timing_repeats: int = 0, extra: str = "") -> dict:
    tmp_path.mkdir(exist_ok=True)
    (tmp_path / "m.toml").write_text(textwrap.dedent(f'''
        name = "trust"
        timing_repeats = {timing_repeats}
        plugins = ["{PLUGINS}"]
        [[groups]]
        scenes = ["paper-s1"]
        methods = {methods!r}
    ''').replace("'", '"') + extra)
    run_matrix(load_matrix(tmp_path / "m.toml"), tmp_path / "out", progress=False)
    store = Store(tmp_path / "out")
    rows = {r["method"]: r for r in store.cells()}
    store.close()
    return rows


@pytest.mark.parametrize("timing_repeats", [0, 2])
def test_non_finite_or_misshapen_output_fails_the_cell_at_that_step(tmp_path, timing_repeats):
    rows = run_plugin_matrix(tmp_path, ["returns-nan", "wrong-shape", "returns-huge"], timing_repeats)
    assert rows["returns-nan"]["status"] == "failed"
    assert "step 3 (t = 0.3 s) returned a non-finite configuration" in rows["returns-nan"]["message"]
    assert rows["wrong-shape"]["status"] == "failed" and "returned shape (2,), expected (3,)" in rows[
        "wrong-shape"]["message"]
    assert rows["returns-huge"]["status"] == "failed"
    assert "non-finite metric(s): velocity_fluctuation = inf" in rows["returns-huge"]["message"]
    for row in rows.values():
        assert row["metrics"] == {}


@pytest.mark.parametrize("method, part", [
    ("widens-limits", "robot joint limits"),
    ("shrinks-obstacle", "scene geometry (robot and obstacles)"),
    ("replaces-criterion", "criterion"),
    ("edits-offsets", "distance model"),
])
def test_a_method_that_changes_its_problem_fails_and_cannot_bend_the_measurement(tmp_path, method, part):
    rows = run_plugin_matrix(tmp_path, [method, "stepwise"])
    assert rows[method]["status"] == "failed"
    assert f"the method changed the problem it was handed: {part}" in rows[method]["message"]
    # the next cell in the same process is measured as in a process of its own
    alone = run_plugin_matrix(tmp_path / "alone", ["stepwise"])
    untimed = lambda m: {k: v for k, v in m.items() if k not in TIMING_COLUMNS}  # noqa: E731
    assert rows["stepwise"]["status"] == "ok"
    assert untimed(rows["stepwise"]["metrics"]) == untimed(alone["stepwise"]["metrics"])
    assert load_problem("paper-s1").robot.model.upperPositionLimit[0] == pytest.approx(math.pi)


def test_the_same_method_run_clean_is_ok(tmp_path):
    rows = run_plugin_matrix(tmp_path, ["returns-nan"], extra='[groups.params.returns-nan]\nat = 1000\n')
    assert rows["returns-nan"]["status"] == "ok"
    assert rows["returns-nan"]["metrics"]["max_tracking_error_m"] < 1e-12


def test_compare_flags_a_finite_metric_turning_non_finite(tmp_path):
    ramp = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])
    write_store(tmp_path / "a", [("paper-s1", "gpm", {}, make_series(ramp, error=1e-4), "ok")])
    broken = make_series(ramp, error=1e-4)
    broken.end_point[3] = np.nan
    write_store(tmp_path / "b", [("paper-s1", "gpm", {}, broken, "ok")])
    result = compare(tmp_path / "a", tmp_path / "b")
    assert set(result.regressions.metric) >= {"max_tracking_error_m", "rms_tracking_error_m"}


def test_plugin_code_or_default_change_gives_new_keys(tmp_path):
    plugin = tmp_path / "p.py"
    plugin.write_text(PLUGINS.read_text())
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "stale"\ntiming_repeats = 0\nplugins = ["p.py"]\n[[groups]]\nscenes = ["paper-s1"]\n'
                      'methods = ["returns-nan"]\n[groups.params.returns-nan]\nat = 1000\n')
    first = load_matrix(matrix).cells[0]
    assert first.resolved_params == {"at": 1000} and first.method_origin == f"file {plugin.resolve()}"
    summary = run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    assert summary.ran == 1
    plugin.write_text(plugin.read_text().replace('Param("at", int, 3', 'Param("at", int, 4'))
    assert run_matrix(load_matrix(matrix), tmp_path / "out", progress=False).ran == 1  # code changed
    scene = scene_file(tmp_path, "[methods.stepwise]", "[methods.gpm]\nk = -1e-3\n\n[methods.stepwise]")
    base = load_matrix(_one_cell(tmp_path, "paper-s1", "gpm")).cells[0]
    changed = load_matrix(_one_cell(tmp_path, str(scene), "gpm")).cells[0]
    assert base.resolved_params["k"] == -5e-4 and changed.resolved_params["k"] == -1e-3
    assert base.key != changed.key


def _one_cell(tmp_path, scene: str, method: str) -> Path:
    path = tmp_path / f"one-{method}.toml"
    path.write_text(f'[[groups]]\nscenes = ["{scene}"]\nmethods = ["{method}"]\n')
    return path


def test_a_plugin_that_takes_a_built_in_name_is_an_error_naming_both(tmp_path):
    clash = tmp_path / "gpm_again.py"
    clash.write_text('from redbench import Method\n\nclass Mine(Method):\n    name = "gpm"\n'
                     '    def reset(self, problem, q0): pass\n    def step(self, target, t, dt): pass\n')
    matrix = _one_cell(tmp_path, "paper-s1", "gpm")
    with pytest.raises(RedbenchError, match=r"'gpm' is defined twice: built-in and file .*gpm_again.py"):
        load_matrix(matrix, extra_plugins=(clash,))
    twin = tmp_path / "twin.py"
    twin.write_text(PLUGINS.read_text())
    with pytest.raises(RedbenchError, match="is defined twice: file .*misbehaving.py and file .*twin.py"):
        load_matrix(matrix, extra_plugins=(PLUGINS, twin))


def test_reach_check_at_the_boundary_both_ways(tmp_path):
    stretched = load_problem(_stretched(tmp_path))  # q0 = 0: W exactly at full reach
    assert np.linalg.norm(stretched.robot.task_point(stretched.q0)) == pytest.approx(0.3, abs=1e-15)
    manifold = stretched.robot.manifold("xy")
    assert manifold.feasible_interval(np.array([0.0, 0.3 + 0.5e-9])) is not None  # within the 1e-9 m tolerance
    assert manifold.feasible_interval(np.array([0.0, 0.3 + 2e-9])) is None  # beyond it
    base = manifold.feasible_interval(np.array([0.0, 0.0]))
    assert base is not None and base.high - base.low == pytest.approx(2 * math.pi)
    point = manifold.configuration(np.array([0.0, 0.0]), np.array([0.3]), 1)
    assert point.feasible and np.linalg.norm(fk_3r_joints(point.q)[-1]) < 1e-12  # by hand FK: at the base


def _stretched(tmp_path) -> Path:
    """S1 from the stretched q0 = 0 (W at (0, 300) mm) along a short line inwards, obstacle away."""
    text = S1.replace('q0 = ["pi/6", "pi/6", "pi/2"]', "q0 = [0, 0, 0]")
    text = text.replace("centre = [85, 60]", "centre = [150, 60]").replace("to = [146.6, 10]", "to = [0, 250]")
    path = tmp_path / "stretched.toml"
    path.write_text(text)
    return path


def test_a_path_beyond_reach_is_still_refused(tmp_path):
    text = _stretched(tmp_path).read_text().replace("to = [0, 250]", "to = [0, 300.001]")
    path = tmp_path / "beyond.toml"
    path.write_text(text)
    with pytest.raises(InfeasibleProblemError, match="leaves the reach"):
        load_problem(path)
