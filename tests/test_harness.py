"""The harness itself, checked against hand computations: its per-sample measurements on a known
trajectory, claims that must pick the scene's own cells, and `--rerun failed`."""

import math
import sqlite3
import textwrap
from pathlib import Path

import numpy as np
import pytest

from redbench.problem.catalog import load_problem
from redbench.problem.path import PathSamples
from redbench.reporting.claims import HOLDS
from redbench.reporting.results_view import ResultsView
from redbench.running.cell import harness_series
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from redbench.running.simulate import Trajectory
from redbench.running.store import Store
from tests.handcalc import fk_3r_joints, point_segment_distance
from tests.synthetic import claims_of, make_series, write_store

CENTRE, RADIUS = np.array([0.085, 0.060]), 0.040  # S1's circle (m)
K_P, LAMBDA = 1.0 / 1e-6, 0.045  # 1 per mm², 45 mm


def test_harness_measurements_by_hand_on_a_known_trajectory():
    problem = load_problem("paper-s1")
    rng = np.random.default_rng(3)
    q = np.vstack([problem.q0, problem.q0 + rng.normal(0, 0.3, (6, 3))])
    q[3] = [math.pi / 2, -math.pi / 2, 0.0]  # a link through the circle: a contact
    samples = PathSamples(times=np.arange(7) * 0.1, points=np.zeros((7, 3)))
    series = harness_series(problem, Trajectory(samples, q, np.zeros(7)), np.zeros(7))
    for k in range(7):
        joints = fk_3r_joints(q[k])
        np.testing.assert_allclose(series.end_point[k][:2], joints[-1], atol=1e-12)
        centre_to_links = [point_segment_distance(CENTRE, joints[i], joints[i + 1]) for i in range(3)]
        d_min = min(centre_to_links)  # the paper's d_min: from the circle's centre
        assert series.d_min[k] == pytest.approx(d_min, abs=1e-12)
        assert series.clearance[k] == pytest.approx(d_min - RADIUS, abs=1e-12)  # coal: surface to segment
        h = K_P * (d_min - LAMBDA) ** 2 if d_min <= LAMBDA else 0.0  # Eq. 5
        assert series.h[k] == pytest.approx(h, rel=1e-9, abs=1e-12)
        assert series.contacts[k] == sum(d <= RADIUS for d in centre_to_links)
    assert series.contacts[3] >= 1


RAMP = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])


def test_claims_read_the_scenes_own_cells_not_the_k_sweep(tmp_path):
    """The stepwise cells at the scene's k track exactly; the k-sweep cells beside them do not and
    fluctuate the other way: a claim that picked a sweep cell would flip its verdict."""
    jumpy = RAMP.copy()
    jumpy[5:] += 0.5
    exact, off = make_series(RAMP), make_series(RAMP, error=1e-3)
    cells = []
    for scene in ("paper-s1", "paper-s2", "paper-s2-lambda40", "window"):
        cells.append((scene, "stepwise", {}, exact if scene != "paper-s2" else make_series(jumpy), "ok"))
        cells += [(scene, "stepwise", {"k": k}, off, "ok") for k in (0.001, 0.006)]
    cells[-1] = ("paper-s2-lambda40", "stepwise", {"k": 0.006}, make_series(jumpy), "ok")
    write_store(tmp_path / "s", cells)
    found = claims_of(tmp_path / "s")
    assert found["1"].verdict == HOLDS  # would fail on the 1 mm sweep cells
    assert found["4"].verdict == HOLDS  # λ 40 (own cell smooth) below λ 45 (own cell jumpy)
    assert found["7b"].verdict != HOLDS  # the sweep cells' 1 mm error is what 7b must see


def test_every_ok_cell_of_a_run_has_its_whole_series(tmp_path):
    """Over 134 cells (two scenes and 64 family instances, each × two methods; keys spread over every hex
    digit) every ok cell has its whole series and the store lists exactly those keys: a store that dropped the
    series of cells whose key matches a pattern (say, one leading hex digit of 16) fails here; the series of the
    instances past ``series = 60`` are not stored, and not listed."""
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s1", "window"]\n'
                      'methods = ["stepwise", "gpm", "qp"]\n'
                      '[[groups]]\nscenes = ["planar3r-near-path:64"]\nmethods = ["stepwise", "gpm"]\nseries = 60\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    store = Store(tmp_path / "out", readonly=True)
    cells = store.cells()
    assert len(cells) == 134 and len({c["key"][0] for c in cells}) == 16
    kept = set()
    for cell in cells:
        assert cell["status"] == "ok"
        late = cell["scene"].startswith("planar3r-near-path#") and int(cell["scene"].split("#")[1]) >= 60
        series = store.series(cell["key"])
        if late:
            assert series is None
            continue
        kept.add(cell["key"])
        assert series is not None and len(series.t) == cell["metrics"]["steps"] + 1
        assert np.all(np.isfinite(series.q)) and np.all(np.isfinite(series.clearance))
    assert store.series_keys() == kept and len(kept) == 126
    store.close()


def test_rerun_failed_reruns_exactly_the_failed_cells(tmp_path):
    plugin = Path(__file__).parent / "plugins" / "faults.py"
    matrix = tmp_path / "m.toml"
    matrix.write_text(textwrap.dedent(f'''
        name = "rerun"
        timing_repeats = 0
        plugins = ["{plugin}"]
        [[groups]]
        scenes = ["paper-s1", "paper-s2"]
        methods = ["fails", "gpm"]
    '''))
    out = tmp_path / "out"
    run_matrix(load_matrix(matrix), out, progress=False)

    def finished() -> dict:
        with sqlite3.connect(out / "results.sqlite") as conn:
            rows = conn.execute("SELECT scene, method, finished, status FROM cells")
            return {(s, m): (f, st) for s, m, f, st in rows}

    before = finished()
    summary = run_matrix(load_matrix(matrix), out, rerun="failed", progress=False)
    after = finished()
    assert summary.ran == 2
    for key, (when, status) in before.items():
        changed = after[key][0] != when
        assert changed == (status != "ok"), key
    assert set(after) == set(before)


def test_a_failed_cell_counts_at_the_penalty_in_the_summary(tmp_path):
    from redbench.reporting.pooled import FAILURE_PENALTY, summary_table

    write_store(tmp_path / "s", [("paper-s1", "a", {}, make_series(RAMP, error=1e-3), "ok"),
                                 ("paper-s1", "b", {}, make_series(RAMP, error=2e-3), "ok"),
                                 ("paper-s1", "c", {}, None, "failed")])
    view = ResultsView(tmp_path / "s")
    table = summary_table(view.cells)
    view.close()
    rows = {r[0]: r for r in table.rows}
    error_column = table.header.index("max error (SGM ratio)")
    ratio = lambda label: float(rows[label][error_column])  # noqa: E731
    shift = 1e-6
    assert ratio("b") == pytest.approx((2e-3 + shift) / (1e-3 + shift), rel=1e-2)
    assert ratio("c") == pytest.approx((FAILURE_PENALTY * 2e-3 + shift) / (1e-3 + shift), rel=1e-2)
    assert rows["c"][3] == "0%" and rows["a"][3] == "100%"
