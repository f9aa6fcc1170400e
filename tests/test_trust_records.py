"""What a store records about where and how its numbers were taken, and what reports and comparisons then say:
the timing conditions of the runs that produced the cells, a subset selected with --only, the machine every
cell was timed on (never compared across machines), a method's origin that changed between two stores."""

from __future__ import annotations

import json
import shutil
import socket
import sqlite3

import numpy as np

from redbench.reporting.compare import compare, describe
from redbench.reporting.report import build_report
from redbench.running.export import subset_note
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from redbench.running.store import Store
from tests.synthetic import make_series, write_store

RAMP = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])
MATRIX = 'name = "m"\ntiming_repeats = 1\n[[groups]]\nscenes = ["paper-s1", "paper-s2"]\nmethods = ["gpm"]\n'


def _header(text: str, row: str) -> str:
    return next(line for line in text.splitlines() if line.startswith(f"| {row} |"))


def test_timing_conditions_are_those_of_the_runs_that_produced_the_cells(tmp_path):
    """A rerun that runs no cell must not relabel the stored timings with its own conditions."""
    matrix = tmp_path / "m.toml"
    matrix.write_text(MATRIX)
    out = tmp_path / "out"
    run_matrix(load_matrix(matrix), out, progress=False)
    with sqlite3.connect(out / "results.sqlite") as conn:  # the first run's conditions, marked
        env = json.loads(conn.execute("SELECT environment FROM runs WHERE id = 1").fetchone()[0])
        env["timing"] = {"load_average_1min": 42.0, "cpus": 2, "workers": 7, "contended": True}
        conn.execute("UPDATE runs SET environment = ? WHERE id = 1", (json.dumps(env),))
    conn.close()
    assert run_matrix(load_matrix(matrix), out, progress=False).ran == 0
    row = _header(build_report(out)[0].read_text(), "timing conditions")
    assert "7 worker(s), load average 42.0" in row and "CONTENDED" in row
    where = _header((out / "report.md").read_text(), "timed on")
    assert socket.gethostname() in where and "2 cells" in where


def test_every_cell_records_the_machine_it_was_timed_on(tmp_path):
    matrix = tmp_path / "m.toml"
    matrix.write_text(MATRIX)
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    store = Store(tmp_path / "out", readonly=True)
    for cell in store.cells():
        where = cell["timed_on"]
        assert where["host"] == socket.gethostname() and where["cpus"] >= 1 and where["calibration_us"] > 0
    store.close()


def test_reports_and_exports_say_when_they_cover_a_subset(tmp_path, capsys):
    from redbench.cli import main

    matrix = tmp_path / "m.toml"
    matrix.write_text(MATRIX)
    out = tmp_path / "out"
    run_matrix(load_matrix(matrix), out, progress=False)
    run_matrix(load_matrix(matrix, only="paper-s1/*"), out, rerun="all", progress=False)
    assert "selected 1 of the matrix's 2 cells with --only 'paper-s1/*'" in subset_note(out)
    row = _header(build_report(out)[0].read_text(), "cells")
    assert "A SUBSET: the latest run selected 1 of the matrix's 2 cells" in row
    assert main(["export", str(out), "--csv", str(tmp_path / "c.csv")]) == 0
    assert "a subset: the latest run selected 1 of the matrix's 2 cells" in capsys.readouterr().out
    run_matrix(load_matrix(matrix), out, progress=False)  # the whole matrix again: no note
    assert subset_note(out) == "" and "SUBSET" not in _header(build_report(out)[0].read_text(), "cells")


HOST_A = {"host": "node-a", "cpu": "CPU A", "cpus": 8, "calibration_us": 4000.0}
HOST_B = {"host": "node-b", "cpu": "CPU B", "cpus": 64, "calibration_us": 2500.0}


def test_timings_from_two_machines_are_never_pooled_or_compared_silently(tmp_path):
    """Workers that report different hosts: the report names both and says its step times pool them;
    compare --timing does not judge a cell whose step times come from another machine in the other store, and
    says how many; from the same machine a doubled step time is a regression."""
    cells = [("paper-s1", "gpm", {}, make_series(RAMP), "ok"), ("paper-s1", "qp", {}, make_series(RAMP), "ok")]
    a = write_store(tmp_path / "a", cells, timed_on={("paper-s1", "gpm"): HOST_A, ("paper-s1", "qp"): HOST_B})
    row = _header(build_report(a)[0].read_text(), "timed on")
    assert row.startswith("| timed on | SEVERAL MACHINES (2)") and "node-a (CPU A, 8 processors): 1 cells" in row
    b = tmp_path / "b"
    shutil.copytree(a, b)
    with sqlite3.connect(b / "results.sqlite") as conn:
        for key, metrics in conn.execute("SELECT key, metrics FROM cells").fetchall():
            m = json.loads(metrics)
            m["median_step_s"] *= 2
            conn.execute("UPDATE cells SET metrics = ? WHERE key = ?", (json.dumps(m), key))
        conn.execute("UPDATE cells SET timed_on = ? WHERE method = 'gpm'", (json.dumps(HOST_B),))
    conn.close()
    result = compare(a, b, timing=True)
    assert result.cross_machine == 1  # gpm: node-a in A, node-b in B
    assert set(zip(result.regressions.method, result.regressions.metric)) == {("qp", "median_step_s")}
    assert "1 cell(s) were timed on different machines" in describe(result, 0.05)
    assert compare(a, b, timing=False).cross_machine == 0


def test_compare_names_a_method_whose_origin_differs(tmp_path):
    cells = [("paper-s1", "gpm", {}, make_series(RAMP), "ok")]
    a = write_store(tmp_path / "a", cells, origin="built-in")
    b = write_store(tmp_path / "b", cells, origin="file /somewhere/gpm_fork.py")
    text = describe(compare(a, b), 0.05)
    assert "method origin differs: gpm: built-in -> file /somewhere/gpm_fork.py" in text
    assert "origin differs" not in describe(compare(a, a), 0.05)


def test_timing_conditions_flag_load_before_or_during_the_run(monkeypatch):
    """Contended when the other work, max(load before, load during − workers), plus the run's workers exceeds the
    processors (by more than half a processor): one worker at a load of 8.4 on two processors is contended."""
    from redbench.running import runner

    monkeypatch.setattr(runner, "max_workers", lambda: 2)
    assert runner.timing_conditions(1, load=8.4)["contended"]
    assert not runner.timing_conditions(1, load=0.3)["contended"]
    assert not runner.timing_conditions(2, load=0.4)["contended"]  # 2.4 ≤ 2.5
    assert runner.timing_conditions(2, load=0.7)["contended"]
    # quiet before, busy during: the load at the end less this run's own 2 workers is 3.1 of other work
    during = runner.timing_conditions(2, load=0.1, during=5.1)
    assert during["contended"] and during["load_average_1min_after"] == 5.1
    assert not runner.timing_conditions(2, load=0.1, during=2.3)["contended"]  # only its own workers
