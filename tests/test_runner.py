"""The runner: executors agree, a killed run resumes, failures and timeouts are rows."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from redbench.running.export import cells_frame, export
from redbench.running.matrix import load_matrix
from redbench.running.metrics import TIMING_COLUMNS
from redbench.running.runner import run_matrix
from redbench.running.store import Store

ROOT = Path(__file__).resolve().parent.parent

SMALL = """
name = "small"
timing_repeats = 1
[[groups]]
scenes = ["paper-s1", "window"]
methods = ["stepwise", "gpm-adaptive"]
[[groups]]
scenes = ["paper-s2"]
methods = ["qp"]
[groups.params.qp]
solver = ["daqp", "quadprog"]
"""


def non_timing(directory) -> pd.DataFrame:
    return cells_frame(directory).drop(columns=[*TIMING_COLUMNS, "timed_on"])


@pytest.mark.slow
def test_three_executors_give_identical_non_timing_results(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    matrix = load_matrix(path)
    run_matrix(matrix, tmp_path / "local", progress=False)
    run_matrix(matrix, tmp_path / "pool", workers=2, progress=False)
    run_matrix(matrix, tmp_path / "dask", executor="dask", workers=2, progress=False)
    local = non_timing(tmp_path / "local")
    assert len(local) == 6 and set(local.status) == {"ok"}
    pd.testing.assert_frame_equal(local, non_timing(tmp_path / "pool"))
    pd.testing.assert_frame_equal(local, non_timing(tmp_path / "dask"))


def test_rerun_skips_finished_cells_and_export_writes_every_column(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    matrix = load_matrix(path, only="paper-s1/*")
    first = run_matrix(matrix, tmp_path / "out", progress=False)
    again = run_matrix(matrix, tmp_path / "out", progress=False)
    assert (first.ran, again.ran, again.skipped_stored) == (2, 0, 2)
    forced = run_matrix(matrix, tmp_path / "out", rerun="all", progress=False)
    assert forced.ran == 2
    frame = export(tmp_path / "out", csv=tmp_path / "cells.csv", parquet=tmp_path / "cells.parquet")
    csv = pd.read_csv(tmp_path / "cells.csv")
    expected = ["scene", "method", "params", "repeat", "status", "message", "steps", "max_tracking_error_m",
                "rms_tracking_error_m", "max_orientation_error_rad", "min_clearance_m", "min_clearance_after_q0_m",
                "initial_clearance_m", "min_dmin_m", "collisions"]
    smoothness = ["velocity_fluctuation", "rms_joint_acceleration", "max_joint_speed", "max_joint_step",
                  "velocity_variation", "joint_travel_per_m"]
    expected += smoothness + [f"{m}_prismatic" for m in smoothness]
    expected += ["longest_stall_samples", "stalled", "on_path", "final_H", "max_H", "sum_H", "sum_H_after_q0",
                 "speed_limit_ratio", "acceleration_limit_ratio", "jerk_limit_ratio", "executable_as_timed",
                 "acceleration_limit_ratio_in_motion", "jerk_limit_ratio_in_motion", "executable_in_motion",
                 "time_optimal_duration_s", "time_optimal_gridpoints", "duration_ratio", "timed_runs",
                 "median_step_s", "p90_step_s", "total_s"]
    expected += ["knife_edge", "knife_edge_flips", "probe_max_dq"]
    expected += ["resolved_params", "method_origin", "diagnostics", "timed_on"]
    assert list(csv.columns) == expected
    assert len(csv) == len(frame) == 2 and len(pd.read_parquet(tmp_path / "cells.parquet")) == 2
    store = Store(tmp_path / "out")
    cell = store.cells()[0]
    series = store.series(cell["key"])
    assert len(series.t) == cell["metrics"]["steps"] + 1 == 11
    store.close()


PLUGIN = textwrap.dedent('''
    import time
    import numpy as np
    from redbench.errors import MethodFailure
    from redbench import Method, Param

    class _Base(Method):
        def reset(self, problem, q0):
            self.q, self.k = np.array(q0, float), 0

    class FailsAtThree(_Base):
        name = "fails-at-three"
        def step(self, target, t, dt):
            self.k += 1
            if self.k == 3:
                raise MethodFailure("no solution at step 3")
            return self.q

    class Slow(_Base):
        name = "slow"
        def step(self, target, t, dt):
            time.sleep(0.05)
            return self.q

    class Buggy(_Base):
        name = "buggy"
        def step(self, target, t, dt):
            return 1 / 0
''')


def test_failed_timed_out_and_crashed_cells_are_rows_and_the_run_goes_on(tmp_path):
    (tmp_path / "plugin.py").write_text(PLUGIN)
    (tmp_path / "m.toml").write_text(textwrap.dedent('''
        name = "faults"
        timing_repeats = 0
        plugins = ["plugin.py"]
        [[groups]]
        scenes = ["paper-s1"]
        methods = ["fails-at-three", "slow", "buggy", "stepwise"]
        [[groups]]
        scenes = ["panda-spheres"]
        methods = ["stepwise"]
        [groups.params.stepwise]
        manifold = "analytic"
    '''))
    run_matrix(load_matrix(tmp_path / "m.toml"), tmp_path / "out", timeout=0.2, progress=False)
    rows = {(r["scene"], r["method"]): r for r in Store(tmp_path / "out").cells()}
    assert rows[("paper-s1", "fails-at-three")]["status"] == "failed"
    assert "no solution at step 3" in rows[("paper-s1", "fails-at-three")]["message"]
    assert rows[("paper-s1", "slow")]["status"] == "timeout"
    assert "limit 0.2 s" in rows[("paper-s1", "slow")]["message"]
    assert rows[("paper-s1", "buggy")]["status"] == "crashed"
    assert "ZeroDivisionError" in rows[("paper-s1", "buggy")]["message"]
    assert rows[("paper-s1", "stepwise")]["status"] == "ok"
    assert rows[("panda-spheres", "stepwise")]["status"] == "failed"
    assert "no analytic manifold" in rows[("panda-spheres", "stepwise")]["message"]


KILL = """
name = "kill"
timing_repeats = 2
[[groups]]
scenes = ["paper-gpm"]
methods = ["gpm-adaptive"]
[groups.params.gpm-adaptive]
psi = [-1.0, -0.9, -0.8, -0.7, -0.6, -0.5, -0.4, -0.3, -0.2]
period = [0.001, 0.002]
"""


def _count(db: Path) -> int:
    if not db.exists():
        return 0
    try:
        with sqlite3.connect(db, timeout=5) as conn:
            return conn.execute("SELECT COUNT(*) FROM cells").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_sigkill_part_way_then_resume_stores_every_cell_once(tmp_path):
    (tmp_path / "kill.toml").write_text(KILL)
    out = tmp_path / "out"
    db = out / "results.sqlite"
    cmd = [sys.executable, "-m", "redbench.cli", "run", str(tmp_path / "kill.toml"), "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while _count(db) < 3 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    stored = _count(db)
    assert 3 <= stored < 18, stored
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    store = Store(out)
    cells = store.cells()
    assert len(cells) == 18 and len({c["key"] for c in cells}) == 18
    assert all(c["status"] == "ok" for c in cells)
    assert store.integrity() == "ok"
    for c in cells:  # every stored cell has its whole series, exactly once
        n = len(store.series(c["key"]).t)
        assert n == c["metrics"]["steps"] + 1
    store.close()


GATED = """
name = "gated"
timing_repeats = 0
plugins = ["{plugin}"]
[[groups]]
scenes = ["paper-gpm"]
methods = ["gated"]
[groups.params.gated]
label = [1, 2, 3, 4, 5, 6, 7, 8]
"""


@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_stops_cleanly_with_finished_cells_stored(tmp_path, workers):
    """Synchronised on the store, not on a race: the gated method (tests/plugins/faults.py) lets exactly two
    cells finish and holds every later one, so the SIGINT always lands with two cells stored and six running
    or waiting, however fast the machine."""
    gate = tmp_path / "gate"
    gate.mkdir()
    (tmp_path / "gated.toml").write_text(GATED.format(plugin=ROOT / "tests" / "plugins" / "faults.py"))
    out = tmp_path / "out"
    db = out / "results.sqlite"
    cmd = [sys.executable, "-m", "redbench.cli", "run", str(tmp_path / "gated.toml"), "--out", str(out),
           "--workers", workers]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, "REDBENCH_TEST_GATE": str(gate)})
    deadline = time.time() + 120
    while _count(db) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before the signal: the gate did not hold"
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-500:]
    assert "interrupted: every finished cell is stored" in err
    store = Store(out)
    cells = store.cells()
    assert len(cells) == 2 and all(c["status"] == "ok" for c in cells)
    assert store.integrity() == "ok"
    store.close()


def test_a_store_written_before_cell_series_is_still_read(tmp_path):
    """Stores of earlier versions kept a row per sample in `series`, vectors as JSON or bytes."""
    import json as _json
    import sqlite3 as _sqlite3

    import numpy as np

    store = Store(tmp_path / "old")
    store.close()
    with _sqlite3.connect(tmp_path / "old" / "results.sqlite") as conn:
        conn.execute("DROP TABLE cell_series")
        for k in range(3):
            q = _json.dumps([0.1 * k, 0.2, 0.3]) if k < 2 else np.array([0.2, 0.2, 0.3], "<f8").tobytes()
            conn.execute("INSERT INTO series VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                         ("old-key", k, 0.1 * k, q, _json.dumps([1.0, 2.0, 0.0]), _json.dumps([1.0, 2.0, 0.0]),
                          0.04, 0.01, 0.0, 0, 1e-4))
    series = Store(tmp_path / "old", readonly=True).series("old-key")
    np.testing.assert_allclose(series.q, [[0.0, 0.2, 0.3], [0.1, 0.2, 0.3], [0.2, 0.2, 0.3]])
    assert series.target.shape == (3, 3) and list(series.contacts) == [0, 0, 0]
