"""Bad input at the command line: one clear line naming the file and what to do, exit 2, no
traceback, and results already stored never lost."""

import shutil
import sqlite3
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from redbench.running.store import Store
from tests.synthetic import make_series, write_store

ROOT = Path(__file__).resolve().parent.parent
S1_TEXT = (ROOT / "robots" / "scenes" / "paper-s1.toml").read_text()


def redbench(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "redbench.cli", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


def one_line_error(proc: subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error" in line]
    assert len(errors) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in errors[0], errors[0]


@pytest.fixture
def store_dir(tmp_path) -> Path:
    import numpy as np

    ramp = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])
    return write_store(tmp_path / "store", [("paper-s1", "gpm", {}, make_series(ramp), "ok")])


def one_cell_matrix(tmp_path: Path) -> Path:
    path = tmp_path / "one.toml"
    path.write_text('name = "one"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n')
    return path


def test_out_is_a_file(tmp_path):
    (tmp_path / "file").write_text("x")
    one_line_error(redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(tmp_path / "file")),
                   "is a file, not a directory")


def test_out_unwritable_as_root_too(tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")  # a file where a folder should be: no user can create below it
    one_line_error(redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(blocker / "sub")),
                   "cannot create the results directory")


@pytest.mark.parametrize("content", [b"not a database at all" * 100, b"SQLite format 3\x00" + b"\xff" * 200])
def test_a_store_that_is_not_sqlite(tmp_path, content, cli):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.sqlite").write_bytes(content)
    for args in (["run", str(one_cell_matrix(tmp_path)), "--out", str(out)], ["export", str(out), "--csv", "x.csv"],
                 ["report", str(out)]):
        proc = cli(*args, cwd=tmp_path)
        one_line_error(proc, str(out / "results.sqlite"))
    assert (out / "results.sqlite").read_bytes() == content  # never overwritten


def test_a_truncated_store(tmp_path, store_dir, cli):
    data = (store_dir / "results.sqlite").read_bytes()
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "results.sqlite").write_bytes(data[: len(data) // 3])
    for args in (["export", str(broken), "--csv", str(tmp_path / "x.csv")], ["report", str(broken)]):
        one_line_error(cli(*args), "results")


def test_a_read_only_store_can_be_exported_and_reported(tmp_path, store_dir):
    for path in store_dir.iterdir():
        path.chmod(stat.S_IRUSR)
    csv = tmp_path / "cells.csv"
    proc = redbench("export", str(store_dir), "--csv", str(csv))
    assert proc.returncode == 0, proc.stderr
    assert "paper-s1,gpm" in csv.read_text()
    for path in store_dir.iterdir():
        path.chmod(stat.S_IRUSR | stat.S_IWUSR)


@pytest.mark.parametrize("target", ["dir", "missing/dir/x.csv"])
def test_export_to_a_directory_or_missing_folder(tmp_path, store_dir, target):
    (tmp_path / "dir").mkdir()
    one_line_error(redbench("export", str(store_dir), "--csv", str(tmp_path / target)), "cannot write the export",
                   str(tmp_path / target), "the store is unchanged")


def test_no_store_at_all(tmp_path, cli):
    for args in (["export", str(tmp_path), "--csv", "x.csv"], ["report", str(tmp_path)],
                 ["compare", str(tmp_path), str(tmp_path)]):
        one_line_error(cli(*args, cwd=tmp_path), "no results store at")


def test_best_on_a_folder_without_a_store_creates_nothing(tmp_path, cli):
    """As export, report and compare: one line, exit 2, and no results.sqlite left behind (it wrote a 53 KB one)."""
    for folder in (tmp_path / "empty", tmp_path / "missing"):
        (tmp_path / "empty").mkdir(exist_ok=True)
        one_line_error(cli("best", str(folder), cwd=tmp_path), "no results store at", str(folder))
        assert not (folder / "results.sqlite").exists()


@pytest.mark.parametrize("args, fragments", [
    (["best", "STORE", "--instances", "-1"], ("--instances", "an integer in [0, 100000]", "'-1'")),
    (["best", "STORE", "--family", "no-such-family"], ("--family 'no-such-family'", "known: iiwa-pose-clutter")),
    (["perf", "--methods", "bogus"], ("--methods 'bogus'", "known: ", "stepwise")),
    (["perf", "--rounds", "1000000000"], ("--rounds", "an integer in [1, 10000]")),
    (["check-robot", "panda", "--samples", "1000000000"], ("--samples", "an integer in [1, 100000]")),
])
def test_counts_and_names_a_user_types_are_checked_before_any_work(tmp_path, store_dir, args, fragments, cli):
    """A negative instance count read as 0, an unknown family ignored, an unknown method timed as an empty table,
    and counts that would run for days: each is one line naming the option and the valid range or names."""
    args = [str(store_dir) if a == "STORE" else a for a in args]
    one_line_error(cli(*args, cwd=tmp_path), *fragments)


def test_report_on_a_run_with_no_cells(tmp_path, cli):
    matrix = tmp_path / "none.toml"
    matrix.write_text('name = "none"\n[filters]\nexclude = ["*"]\n[[groups]]\nscenes = ["paper-s1"]\n'
                      'methods = ["gpm"]\n')
    assert cli("run", str(matrix), "--out", str(tmp_path / "out")).returncode == 0
    one_line_error(cli("report", str(tmp_path / "out")), "no cells", "run a matrix")


def test_a_plugin_file_that_fails_to_import(tmp_path):
    plugin = tmp_path / "broken.py"
    plugin.write_text("import does_not_exist\n")
    one_line_error(redbench("run", str(one_cell_matrix(tmp_path)), "--plugin", str(plugin), "--out",
                            str(tmp_path / "out")), "broken.py cannot be imported", "does_not_exist")
    one_line_error(redbench("list", "methods", "--plugin", str(plugin)), "cannot be imported")


def test_a_dask_scheduler_that_is_not_there(tmp_path):
    proc = redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(tmp_path / "out"), "--executor", "dask",
                    "--scheduler", "tcp://127.0.0.1:9")
    one_line_error(proc, "cannot reach the Dask scheduler tcp://127.0.0.1:9")


def test_scenes_lists_the_good_and_names_the_broken(tmp_path, monkeypatch):
    scenes = tmp_path / "scenes"
    shutil.copytree(ROOT / "robots" / "scenes", scenes)
    (scenes / "zz-broken.toml").write_text("robot = 5\n")
    from redbench.cli import main
    from redbench.problem import scene

    monkeypatch.setattr(scene, "SCENES_DIR", scenes)
    assert main(["scenes"]) == 1


def test_stored_results_survive_a_bad_second_command(tmp_path):
    out = tmp_path / "out"
    assert redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(out)).returncode == 0
    bad = tmp_path / "bad.toml"
    bad.write_text('[[groups]]\nscenes = "paper-s1"\nmethods = ["gpm"]\n')
    one_line_error(redbench("run", str(bad), "--out", str(out)), "bad.toml", "groups[0].scenes")
    store = Store(out, readonly=True)
    assert [c["status"] for c in store.cells()] == ["ok"]
    store.close()
    with sqlite3.connect(out / "results.sqlite") as conn:
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def test_report_markdown_shows_stored_text_as_text(tmp_path):
    import numpy as np

    from redbench.running.cell import CellResult
    from redbench.running.matrix import Cell, cell_key
    from redbench.running.metrics import compute_metrics
    from tests.synthetic import ENV, FakeMatrix

    ramp = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])
    store = Store(tmp_path / "s")
    evil = "<script>alert(1)</script>"
    cells = [Cell("paper-s1", "paper-s1", "gpm", {}, 0, 0, cell_key(b"a", "gpm", {}, 0, "t")),
             Cell("paper-s1", "paper-s1", evil, {}, 0, 0, cell_key(b"a", evil, {}, 0, "t"))]
    run = store.start_run(FakeMatrix(), ENV, tuple(cells))
    series = make_series(ramp)
    store.write(run, cells[0], CellResult(cells[0].key, "ok", "", compute_metrics(series), series, 0.0), "t")
    store.write(run, cells[1], CellResult(cells[1].key, "failed", f"bad | input\nsecond line {evil}", None, None, 0.0),
                "t")
    store.close()
    assert redbench("report", str(tmp_path / "s")).returncode == 0
    md = (tmp_path / "s" / "report.md").read_text()
    html = (tmp_path / "s" / "report.html").read_text()
    assert "<script>" not in md and "&lt;script&gt;alert(1)&lt;/script&gt;" in md
    assert "<script>" not in html
    row = next(line for line in md.splitlines() if "second line" in line)
    assert row.startswith("| paper-s1 |") and "bad \\| input second line" in row  # one table row, pipe escaped


SCHEDULER_CASES = [
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9 is for --executor dask"),
    (["--executor", "dask", "--scheduler", "tcp://127.0.0.1"], "is not a Dask scheduler address"),
    (["--executor", "dask", "--scheduler", "tcp://127.0.0.1:notaport"], "is not a Dask scheduler address"),
]


@pytest.mark.parametrize("extra, fragment", SCHEDULER_CASES)
def test_scheduler_options_that_cannot_work(tmp_path, extra, fragment):
    one_line_error(redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(tmp_path / "out"), *extra), fragment)
    assert not (tmp_path / "out").exists()


def test_a_scheduler_address_where_something_else_answers(tmp_path):
    """A loopback server that answers garbage (a frame length of 2^64 − 1): one line, no 3 EiB allocation."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    server.settimeout(30)
    port = server.getsockname()[1]

    def answer():
        for _ in range(4):  # bounded: at most four connections, then stop
            try:
                conn, _ = server.accept()
            except OSError:
                return
            conn.sendall(b"\xff" * 64)
            conn.close()

    thread = threading.Thread(target=answer, daemon=True)
    thread.start()
    try:
        proc = redbench("run", str(one_cell_matrix(tmp_path)), "--out", str(tmp_path / "out"), "--executor", "dask",
                        "--scheduler", f"tcp://127.0.0.1:{port}")
    finally:
        server.close()
    one_line_error(proc, f"cannot reach the Dask scheduler tcp://127.0.0.1:{port}")


def test_show_checks_the_scenes_method_defaults_and_its_output_paths(tmp_path):
    scene = tmp_path / "s1.toml"
    scene.write_text(S1_TEXT.replace("k = 0.003", 'k = "abc"'))
    one_line_error(redbench("show", str(scene)), str(scene), "methods.stepwise", "'k'")
    one_line_error(redbench("show", "paper-s1", "--plot", str(tmp_path)), "--plot", "a folder")
    assert not (tmp_path.parent / f"{tmp_path.name}.png").exists()
    one_line_error(redbench("show", "paper-s1", "--scene-file", str(tmp_path)), "--scene-file", "a folder")


@pytest.mark.parametrize("pattern", ["paper-s1/gpm[", "paper-s1/[!]"])
def test_an_unclosed_glob_is_refused(tmp_path, pattern):
    matrix = tmp_path / "m.toml"
    matrix.write_text(f'name = "m"\n[filters]\nexclude = ["{pattern}"]\n[[groups]]\nscenes = ["paper-s1"]\n'
                      'methods = ["gpm"]\n')
    one_line_error(redbench("run", str(matrix), "--out", str(tmp_path / "out")), "filters.exclude",
                   "never closes")
    one_line_error(redbench("run", str(one_cell_matrix(tmp_path)), "--only", pattern, "--out", str(tmp_path / "o")),
                   "--only", "never closes")


@pytest.mark.parametrize("damage", ["no runs table", "runs lacks columns"])
def test_a_store_with_missing_tables_is_named(tmp_path, damage, cli):
    import sqlite3

    out = tmp_path / "damaged"
    out.mkdir()
    with sqlite3.connect(out / "results.sqlite") as conn:
        conn.execute("CREATE TABLE cells (key TEXT, run_id INTEGER, scene TEXT, method TEXT, params TEXT, "
                     "repeat INTEGER, status TEXT, message TEXT, metrics TEXT, wall_s REAL)")
        if damage == "runs lacks columns":
            conn.execute("CREATE TABLE runs (id INTEGER)")
    conn.close()
    for args in (["report", str(out)], ["export", str(out), "--csv", str(tmp_path / "x.csv")],
                 ["compare", str(out), str(out)], ["explore", str(out)]):
        one_line_error(cli(*args), str(out / "results.sqlite"), "not a usable redbench store")


def test_compare_into_a_closed_pipe_is_quiet(tmp_path, store_dir):
    proc = subprocess.run(f"{sys.executable} -m redbench.cli compare {store_dir} {store_dir} | head -c 0",
                          shell=True, capture_output=True, text=True, timeout=300,
                          executable="/bin/bash")
    assert "Broken pipe" not in proc.stderr and "Traceback" not in proc.stderr


def test_a_report_on_a_full_disk_keeps_the_old_report_and_leaves_no_figures(tmp_path, store_dir, monkeypatch):
    """A write that fails half way (ENOSPC): report.md keeps its earlier content (not 0 bytes), no partial file
    is left, and the figures/ folder this call made is removed."""
    from pathlib import Path as P

    from redbench.reporting import report

    md, _ = report.build_report(store_dir)
    before = md.read_bytes()
    shutil.rmtree(store_dir / "figures", ignore_errors=True)
    real = P.write_text

    def disk_full(self, text, *args, **kwargs):
        if self.name.startswith(".report.md"):
            real(self, text[: len(text) // 2])
            raise OSError(28, "No space left on device")
        return real(self, text, *args, **kwargs)

    monkeypatch.setattr(P, "write_text", disk_full)
    with pytest.raises(OSError):
        report.build_report(store_dir)
    monkeypatch.setattr(P, "write_text", real)
    assert md.read_bytes() == before
    assert not (store_dir / "figures").exists() and not list(store_dir.glob(".*.partial"))


def test_a_runs_output_into_a_log_is_quiet(tmp_path):
    """Into a pipe (a CI log) the progress bar writes its first and last state, not a line per cell, and no
    qpsolvers warning is printed (OSQP wants sparse matrices: one SparseConversionWarning per QP before)."""
    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\ntiming_repeats = 0\n[[groups]]\nscenes = ["paper-s1", "paper-s2"]\n'
                      'methods = ["qp", "gpm", "stepwise"]\n[groups.params.qp]\nsolver = "osqp"\n')
    proc = redbench("run", str(matrix), "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr
    updates = proc.stderr.replace("\r", "\n").count("cell/s")
    assert 1 <= updates <= 3, proc.stderr  # 6 cells: one line per cell would be 6 or more


def test_list_matrices_counts_family_cells_without_drawing_an_instance(monkeypatch, capsys):
    """Listing five matrices drew thousands of family instances (221 s on an empty cache): now a family's cells
    are counted from its declared n. Any draw fails this test; the confirmatory matrix's count is its declared
    200 instances (5000-5199) x 3 families x 3 methods."""
    from redbench.cli import main
    from redbench.problem import families

    def no_draw(*args, **kwargs):
        raise AssertionError("a listing drew a family instance")

    monkeypatch.setattr(families, "instance", no_draw)
    monkeypatch.setattr(families, "instance_scene", no_draw)
    assert main(["list", "matrices"]) == 0
    lines = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    assert lines["confirmatory"].split()[1] == str(200 * 3 * 3)


def test_list_families_names_a_broken_file_and_lists_the_rest(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "families"
    shutil.copytree(ROOT / "robots" / "families", folder)
    (folder / "aa-broken.toml").write_text('name = "aa-broken"\nsed = 1\n')
    from redbench.cli import main
    from redbench.problem import families

    monkeypatch.setattr(families, "families_dir", lambda: folder)
    assert main(["list", "families"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("aa-broken") and "(broken:" in out[0] and "key 'sed'" in out[0]
    assert "did you mean 'seed'?" in out[0]
    assert len(out) == 1 + len(list((ROOT / "robots" / "families").glob("*.toml")))


def test_a_full_disk_names_the_path_and_what_was_kept(tmp_path, store_dir, monkeypatch):
    """ENOSPC (mocked) while exporting: one line naming the file, no partial file; a store SQLite cannot write
    (SQLITE_FULL) is named as unwritable, not as "not a usable store" to be moved away."""
    import pandas as pd

    from redbench.cli import main
    from redbench.errors import OutputError

    def full(self, path, *args, **kwargs):
        Path(path).write_text("half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", full)
    target = tmp_path / "cells.csv"
    assert main(["export", str(store_dir), "--csv", str(target)]) == 2
    assert not target.exists() and not list(tmp_path.glob(".*partial"))
    monkeypatch.undo()

    class FullConnection:
        def __init__(self, real):
            self.real = real

        def execute(self, sql, *args):
            if sql.startswith("PRAGMA journal_mode"):
                exc = sqlite3.OperationalError("database or disk is full")
                exc.sqlite_errorname = "SQLITE_FULL"
                raise exc
            return self.real.execute(sql, *args)

    real_connect = sqlite3.connect
    monkeypatch.setattr(sqlite3, "connect", lambda *a, **k: FullConnection(real_connect(*a, **k)))
    with pytest.raises(OutputError, match=r"cannot open the store .*results.sqlite for writing: database or disk "
                                          r"is full .*every cell in it kept"):
        Store(store_dir)
    monkeypatch.undo()
    assert len(Store(store_dir, readonly=True).cells()) == 1
