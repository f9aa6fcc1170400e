"""Faults the runner survives: a step that never returns, a method that kills its process, SIGTERM
and SIGKILL of the run, a store write that fails, two runs on one folder, bad arguments."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from redbench.running.store import Store

PLUGIN = Path(__file__).parent / "plugins" / "faults.py"
ROOT = Path(__file__).resolve().parent.parent


def fault_matrix(tmp_path: Path, methods: list[str], scenes: str = '["paper-s1"]', timing: int = 0,
                 file: str = "faults.toml") -> Path:
    path = tmp_path / file
    names = ", ".join(f'"{m}"' for m in methods)
    path.write_text(textwrap.dedent(f'''
        name = "faults"
        timing_repeats = {timing}
        plugins = ["{PLUGIN}"]
        [[groups]]
        scenes = {scenes}
        methods = [{names}]
    '''))
    return path


def statuses(out: Path) -> dict[str, tuple[str, str]]:
    store = Store(out)
    rows = {r["method"]: (r["status"], r["message"]) for r in store.cells()}
    assert store.integrity() == "ok"
    store.close()
    return rows


def redbench(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "redbench.cli", *args], capture_output=True, text=True,
                          timeout=300, **kwargs)


@pytest.mark.parametrize("workers", [1, 2])
def test_stuck_and_dying_cells_are_rows_and_the_run_goes_on(tmp_path, workers):
    matrix = load_matrix(fault_matrix(tmp_path, ["hangs", "exits", "segfaults", "fails", "gpm", "stepwise"]))
    start = time.monotonic()
    summary = run_matrix(matrix, tmp_path / "out", workers=workers, timeout=1.0, progress=False)
    assert time.monotonic() - start < 30
    rows = statuses(tmp_path / "out")
    assert rows["hangs"][0] == "timeout" and "its worker was killed" in rows["hangs"][1]
    assert rows["exits"] == ("crashed", "the worker process died (exit code 3) running this cell")
    assert rows["segfaults"] == ("crashed", "the worker process died (killed by SIGSEGV) running this cell")
    assert rows["fails"][0] == "failed" and "by design" in rows["fails"][1]
    assert rows["gpm"][0] == rows["stepwise"][0] == "ok"
    assert summary.ran == 6 and summary.crashed == 2


def test_timeout_bounds_a_cell_that_never_reaches_its_first_step(tmp_path):
    matrix = load_matrix(fault_matrix(tmp_path, ["hangs-in-reset", "gpm"]))
    start = time.monotonic()
    run_matrix(matrix, tmp_path / "out", timeout=1.0, progress=False)
    assert time.monotonic() - start < 20
    rows = statuses(tmp_path / "out")
    assert rows["hangs-in-reset"][0] == "timeout" and rows["gpm"][0] == "ok"


@pytest.mark.slow
@pytest.mark.parametrize("batched", [False, True])
def test_stuck_and_dying_cells_under_dask(tmp_path, monkeypatch, batched):
    """Batched, the three cells go as one task: it times out (the hang), is run again cell by cell, and each
    cell gets its own status, as unbatched."""
    from redbench.running import runner

    if batched:
        monkeypatch.setattr(runner, "_batches", lambda cells, workers, timeout=None: [tuple(cells)])
    matrix = load_matrix(fault_matrix(tmp_path, ["hangs", "exits", "gpm"]))
    # 4 s, not 1: Dask tells a worker's death by its nanny's restart, which on a loaded machine (the suite runs on
    # both cores) can take longer than a second, and a crash seen after the deadline is reported as a timeout
    run_matrix(matrix, tmp_path / "out", executor="dask", workers=2, timeout=4.0, progress=False)
    rows = statuses(tmp_path / "out")
    assert rows["hangs"][0] == "timeout" and "Dask worker was restarted" in rows["hangs"][1]
    assert rows["exits"][0] == "crashed" and "worker died" in rows["exits"][1]
    assert rows["gpm"][0] == "ok"


def test_exit_codes_crashed_and_strict(tmp_path):
    matrix = fault_matrix(tmp_path, ["fails", "gpm"])
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "a"))
    assert proc.returncode == 0, proc.stderr  # a method that fails is a result
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "b"), "--strict")
    assert proc.returncode == 1 and "1 of the matrix's 2 stored cells are not ok (1 failed) (--strict)" in proc.stderr
    # --strict judges the whole matrix in the store, not only the cells this call ran (none here)
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "b"), "--strict")
    assert proc.returncode == 1 and "ran 0 cells (2 already stored)" in proc.stderr
    assert "1 of the matrix's 2 stored cells are not ok (1 failed) (--strict)" in proc.stderr
    proc = redbench("run", str(fault_matrix(tmp_path, ["fails"])), "--out", str(tmp_path / "d"))
    assert proc.returncode == 1 and "every one of the 1 cells run is not ok; the first" in proc.stderr
    proc = redbench("run", str(fault_matrix(tmp_path, ["exits", "gpm"])), "--out", str(tmp_path / "c"))
    assert proc.returncode == 1 and "1 cell(s) crashed" in proc.stderr and "Traceback" not in proc.stderr


def _children(pid: int) -> list[psutil.Process]:
    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _wait_for_cells(db: Path, n: int, proc) -> None:
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:
            with sqlite3.connect(db, timeout=5) as conn:
                if conn.execute("SELECT COUNT(*) FROM cells").fetchone()[0] >= n:
                    return
        except sqlite3.OperationalError:
            pass
        time.sleep(0.05)
    raise AssertionError("the run did not store cells in time")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_sigterm_or_sigkill_of_the_run_leaves_no_worker_behind(tmp_path, sig):
    matrix = fault_matrix(tmp_path, ["gpm", "hangs"], scenes='["paper-s1", "paper-s2"]')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "redbench.cli", "run", str(matrix), "--out", str(out),
                             "--workers", "2", "--timeout", "600"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    _wait_for_cells(out / "results.sqlite", 1, proc)
    workers = _children(proc.pid)
    assert workers, "the run has no worker processes"
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143 and "interrupted: every finished cell is stored" in err
        assert "Traceback" not in err
    gone, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, f"workers left behind: {alive}"
    store = Store(out)
    assert store.integrity() == "ok" and all(c["status"] == "ok" for c in store.cells())
    store.close()


def test_a_failing_store_write_stops_the_run_with_one_line(tmp_path):
    matrix = fault_matrix(tmp_path, ["gpm", "gpm-adaptive", "stepwise", "qp"], scenes='["paper-timing"]')
    out = tmp_path / "out"
    redbench("run", str(fault_matrix(tmp_path, ["gpm"], scenes='["paper-s1"]', file="first.toml")), "--out", str(out))
    size = (out / "results.sqlite").stat().st_size

    def small_disk():  # as a full disk: writes past the limit fail with EFBIG
        import resource

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (size + 60_000, size + 60_000))

    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "redbench.cli", "run", str(matrix), "--out", str(out)],
                          capture_output=True, text=True, timeout=300, preexec_fn=small_disk)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith("redbench: error")]
    assert len(lines) == 1 and "cannot store cell paper-timing/" in lines[0] and "Traceback" not in proc.stderr
    assert time.monotonic() - start < 60
    store = Store(out)
    assert store.integrity() == "ok"
    for cell in store.cells():  # every stored cell whole: its metrics and every sample of its series
        n = len(store.series(cell["key"]).t)
        assert n == cell["metrics"]["steps"] + 1
    assert "gpm" in {c["method"] for c in store.cells() if c["scene"] == "paper-s1"}  # kept
    store.close()


def test_a_second_run_on_the_same_folder_is_refused(tmp_path):
    matrix = fault_matrix(tmp_path, ["gpm", "hangs"], scenes='["paper-s1"]')
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "redbench.cli", "run", str(matrix), "--out", str(out),
                              "--timeout", "600"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for_cells(out / "results.sqlite", 1, first)
        second = redbench("run", str(matrix), "--out", str(out))
        assert second.returncode == 2
        assert f"is being written by another redbench run (pid {first.pid})" in second.stderr
    finally:
        first.terminate()
        first.wait(timeout=60)
    store = Store(out)
    assert len(store.cells()) == 1  # nothing computed twice, the first run's cell kept
    store.close()


@pytest.mark.parametrize("args, fragment", [
    (["--workers", "0"], "expected a positive integer"),
    (["--workers", "-1"], "expected a positive integer"),
    (["--timeout", "0"], "expected a positive number of seconds"),
    (["--timeout", "nan"], "expected a positive number of seconds"),
    (["--timeout", "-1"], "expected a positive number of seconds"),
    (["--timeout", "inf"], "expected a positive number of seconds"),
])
def test_bad_run_arguments_are_refused(tmp_path, args, fragment):
    proc = redbench("run", "paper", "--out", str(tmp_path / "out"), *args)
    assert proc.returncode == 2 and fragment in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["-1", "nan", "inf"])
def test_bad_compare_threshold_is_refused(tmp_path, value):
    proc = redbench("compare", "a", "b", "--threshold", value)
    assert proc.returncode == 2 and "expected a finite number >= 0" in proc.stderr


def test_workers_are_capped_at_the_processors(tmp_path):
    matrix = fault_matrix(tmp_path, ["gpm"])
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "out"), "--workers", "10000")
    assert proc.returncode == 0 and "--workers 10000 capped at" in proc.stderr


def test_strict_counts_a_timeout_as_not_ok(tmp_path):
    matrix = fault_matrix(tmp_path, ["hangs", "gpm"])
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "t"), "--timeout", "1", "--strict")
    assert proc.returncode == 1 and "1 of the matrix's 2 stored cells are not ok (1 timeout) (--strict)" in proc.stderr


def _wait_for_line(proc, fragment: str, timeout: float = 120) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        line = proc.stdout.readline()
        if fragment in line:
            return
        if not line and proc.poll() is not None:
            break
    raise AssertionError(f"no line with {fragment!r} in time")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL, signal.SIGINT])
def test_a_signal_to_best_with_workers_leaves_no_worker_behind(tmp_path, sig):
    """`best --workers 2` on 40 family instances (cache off): once the first optimum is printed, the signal;
    its pool's workers are gone within 5 s (SIGKILL: the kernel's parent-death signal), SIGTERM and Ctrl-C
    say "interrupted" and exit 143 and 130, and every optimum printed before is stored."""
    from tests.synthetic import write_store

    store = write_store(tmp_path / "store", [(f"planar3r-near-path#{i}", "gpm", {}, None, "failed")
                                             for i in range(40)])
    proc = subprocess.Popen([sys.executable, "-m", "redbench.cli", "best", str(store), "--instances", "40",
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "REDBENCH_CACHE_DIR": ""})
    _wait_for_line(proc, "planar3r-near-path#")
    workers = [p for p in _children(proc.pid) if "resource_tracker" not in " ".join(p.cmdline())]
    assert len(workers) == 2, workers
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, f"workers left behind: {alive}"
    if sig != signal.SIGKILL:
        assert proc.returncode == (143 if sig == signal.SIGTERM else 130), err
        assert "interrupted: the" in err and "optima finished are stored" in err and "Traceback" not in err
    with sqlite3.connect(store / "results.sqlite") as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        assert conn.execute("SELECT COUNT(*) FROM optima").fetchone()[0] >= 1
