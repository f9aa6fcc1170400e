"""The results store: SQLite (standard library) at ``DIR/results.sqlite``.

Tables: ``runs`` (one per ``redbench run``: matrix, start time, environment as JSON),
``cells`` (one row per finished cell: key, scene, method, the parameters the matrix set, every
parameter value used, the method's origin, repeat, status, message, metrics as JSON, the run it
belongs to) and ``cell_series`` (per cell, one little-endian array per column: time, q, target,
end point, d_min, clearance, H_v, contacts, step time, orientation error for pose tasks; stores
written before kept a row per sample in ``series``, still read). A finished cell is written in one
transaction, so a killed run loses at most the cells in flight.
"""

from __future__ import annotations

import json
import sqlite3
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from redbench.errors import OutputError, RedbenchError
from redbench.running.cell import CellResult
from redbench.running.matrix import Cell, canonical_params
from redbench.running.metrics import Series

SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT, matrix TEXT, matrix_path TEXT, started REAL,
    code_version TEXT, environment TEXT);
CREATE TABLE IF NOT EXISTS cells (
    key TEXT PRIMARY KEY, run_id INTEGER, scene TEXT, method TEXT, params TEXT, repeat INTEGER,
    status TEXT, message TEXT, metrics TEXT, wall_s REAL, finished REAL, code_version TEXT,
    resolved_params TEXT, method_origin TEXT, diagnostics TEXT, timed_on TEXT, robustness TEXT);
CREATE TABLE IF NOT EXISTS series (
    key TEXT, step INTEGER, t REAL, q TEXT, target TEXT, end_point TEXT, d_min REAL, clearance REAL,
    h REAL, contacts INTEGER, step_s REAL, PRIMARY KEY (key, step));
CREATE TABLE IF NOT EXISTS cell_series (
    key TEXT PRIMARY KEY, samples INTEGER, joints INTEGER, t BLOB, q BLOB, target BLOB, end_point BLOB,
    d_min BLOB, clearance BLOB, h BLOB, contacts BLOB, step_s BLOB, orientation_error BLOB);
CREATE TABLE IF NOT EXISTS run_cells (run_id INTEGER, key TEXT, PRIMARY KEY (run_id, key));
CREATE TABLE IF NOT EXISTS optima (
    scene TEXT, objective TEXT, scene_digest TEXT, value REAL, grid INTEGER, bound REAL, q BLOB, clearance BLOB,
    h BLOB, joints INTEGER, limits_source TEXT, seconds REAL, PRIMARY KEY (scene, objective));
"""
# a cell's series, one little-endian array per column (``cell_series``); ``series`` (a row per sample)
# is where stores written before kept them, still read
SERIES_COLUMNS = ("t", "q", "target", "end_point", "d_min", "clearance", "h", "contacts", "step_s",
                  "orientation_error")
# SQLite's result codes for a store that is whole but cannot be written here (disk full, read-only, permissions)
WRITE_ERRORS = ("SQLITE_FULL", "SQLITE_IOERR", "SQLITE_READONLY", "SQLITE_CANTOPEN", "SQLITE_PERM")
STATUSES = ("ok", "failed", "timeout", "skipped", "crashed")
# what every store has had since the first: checked when a store is opened, so a damaged or foreign file is
# named with what it lacks instead of failing at its first query
REQUIRED_COLUMNS = {
    "runs": {"id", "matrix", "matrix_path", "started", "code_version", "environment"},
    "cells": {"key", "run_id", "scene", "method", "params", "repeat", "status", "message", "metrics", "wall_s"},
    "run_cells": {"run_id", "key"},
}
# columns added after the first stores were written: (name, SQL type), added on open if missing
ADDED_CELL_COLUMNS = (("resolved_params", "TEXT"), ("method_origin", "TEXT"), ("diagnostics", "TEXT"),
                      ("timed_on", "TEXT"), ("robustness", "TEXT"))


class Store:
    """A results store in ``directory``: created if missing, or opened ``readonly`` (reports,
    exports and comparisons never write; a read-only file or folder is fine for them). A file that
    is not a redbench store raises :class:`RedbenchError` naming it."""

    def __init__(self, directory: str | Path, readonly: bool = False):
        self.directory = Path(directory)
        self.path = self.directory / "results.sqlite"
        try:
            if readonly:
                self.conn = _open_readonly(self.path)
            else:
                self.directory.mkdir(parents=True, exist_ok=True)
                self.conn = sqlite3.connect(self.path, timeout=60)
                self.conn.execute("PRAGMA journal_mode=WAL")
                # WAL + NORMAL: a commit survives the process being killed (SIGKILL) and never corrupts the
                # store; only a power cut may lose the last commits. FULL would fsync every cell.
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self.conn.executescript(SCHEMA)
            present = {row[1] for row in self.conn.execute("PRAGMA table_info(cells)")}
            if not present:
                raise RedbenchError(f"{self.path} holds no redbench results (no cells table)")
            for table, needed in REQUIRED_COLUMNS.items():
                have = present if table == "cells" else {row[1] for row in
                                                         self.conn.execute(f"PRAGMA table_info({table})")}
                missing = sorted(needed - have)
                if missing:
                    what = f"no {table} table" if not have else f"table {table} lacks {', '.join(missing)}"
                    raise RedbenchError(f"{self.path} is not a usable redbench store ({what}); give another folder or "
                                        "move the file away")
            for name, kind in ADDED_CELL_COLUMNS:
                if name not in present and not readonly:
                    self.conn.execute(f"ALTER TABLE cells ADD COLUMN {name} {kind}")
            self.columns = present | {name for name, _ in ADDED_CELL_COLUMNS if not readonly}
            series_present = {row[1] for row in self.conn.execute("PRAGMA table_info(cell_series)")}
            if series_present and "orientation_error" not in series_present and not readonly:
                self.conn.execute("ALTER TABLE cell_series ADD COLUMN orientation_error BLOB")
                series_present.add("orientation_error")
            self.series_columns = tuple(c if c in series_present else f"NULL AS {c}" for c in SERIES_COLUMNS)
            self.tables = {row[0] for row in self.conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        except sqlite3.DatabaseError as exc:
            if getattr(exc, "sqlite_errorname", "").startswith(WRITE_ERRORS):
                raise OutputError(f"cannot open the store {self.path} for writing: {exc} (the disk may be full or "
                                  "the folder read-only); the store is as it was, every cell in it kept") from None
            raise RedbenchError(f"{self.path} is not a usable redbench store ({exc}); give another folder or move "
                                f"the file away") from None
        except OSError as exc:
            raise RedbenchError(f"cannot open the store {self.path}: {exc.strerror or exc}") from None

    def close(self) -> None:
        self.conn.close()

    def _column(self, name: str) -> str:
        """``name``, or NULL for a column an older store does not have (opened read-only)."""
        return name if name in self.columns else f"NULL AS {name}"

    def start_run(self, matrix, environment: dict, cells: tuple[Cell, ...]) -> int:
        with self.conn:
            cur = self.conn.execute(
                "INSERT INTO runs (matrix, matrix_path, started, code_version, environment) VALUES (?, ?, ?, ?, ?)",
                (matrix.name, str(matrix.path), time.time(), environment["code_version"], json.dumps(environment)))
            run_id = cur.lastrowid
            self.conn.executemany("INSERT OR IGNORE INTO run_cells (run_id, key) VALUES (?, ?)",
                                  [(run_id, c.key) for c in cells])
        return run_id

    def update_environment(self, run_id: int, environment: dict) -> None:
        """Replace run ``run_id``'s stored environment (its timing conditions, completed when it ends)."""
        with self.conn:
            self.conn.execute("UPDATE runs SET environment = ? WHERE id = ?", (json.dumps(environment), run_id))

    def finished_statuses(self) -> dict[str, str]:
        return dict(self.conn.execute("SELECT key, status FROM cells"))

    def write(self, run_id: int, cell: Cell, result: CellResult, code_version: str) -> None:
        """Store one finished cell (replacing an earlier row of the same key) in one transaction."""
        with self.conn:
            self.conn.execute("DELETE FROM series WHERE key = ?", (cell.key,))
            self.conn.execute("DELETE FROM cell_series WHERE key = ?", (cell.key,))
            self.conn.execute(
                "INSERT OR REPLACE INTO cells (key, run_id, scene, method, params, repeat, status, message, metrics, "
                "wall_s, finished, code_version, resolved_params, method_origin, diagnostics, timed_on, robustness) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (cell.key, run_id, cell.scene, cell.method, canonical_params(cell.params), cell.repeat, result.status,
                 result.message, json.dumps(result.metrics) if result.metrics else None, result.wall_s, time.time(),
                 code_version, canonical_params(cell.resolved_params), cell.method_origin,
                 json.dumps(result.diagnostics, sort_keys=True) if result.diagnostics else None,
                 json.dumps(result.timed_on, sort_keys=True) if result.timed_on else None,
                 json.dumps(result.robustness, sort_keys=True) if result.robustness else None))
            if result.series is not None and cell.keep_series:
                s = result.series
                blobs = [None if getattr(s, c) is None else
                         np.ascontiguousarray(getattr(s, c), dtype="<i8" if c == "contacts" else "<f8").tobytes()
                         for c in SERIES_COLUMNS]
                self.conn.execute(f"INSERT INTO cell_series (key, samples, joints, {', '.join(SERIES_COLUMNS)}) "
                                  f"VALUES ({', '.join('?' * (3 + len(SERIES_COLUMNS)))})",
                                  (cell.key, len(s.t), s.q.shape[1], *blobs))

    def _run_where(self, clause: str, args: tuple) -> dict | None:
        row = self.conn.execute("SELECT id, matrix, started, code_version, environment, matrix_path FROM runs "
                                f"{clause}", args).fetchone()
        if row is None:
            return None
        return {"id": row[0], "matrix": row[1], "started": row[2], "code_version": row[3],
                "environment": json.loads(row[4]), "matrix_path": row[5]}

    def latest_run(self) -> dict | None:
        return self._run_where("ORDER BY id DESC LIMIT 1", ())

    def run(self, run_id: int) -> dict | None:
        """The run ``run_id`` (matrix, start, code version, environment, matrix file), or None."""
        return self._run_where("WHERE id = ?", (run_id,))

    def cells(self, run_id: int | None = None) -> list[dict]:
        """Cell rows (of the matrix of run ``run_id``, or all), sorted by scene, method, params, repeat."""
        query = ("SELECT key, run_id, scene, method, params, repeat, status, message, metrics, wall_s, "
                 f"{self._column('resolved_params')}, {self._column('method_origin')}, {self._column('diagnostics')}, "
                 f"{self._column('timed_on')}, {self._column('robustness')} FROM cells")
        args: tuple = ()
        if run_id is not None:
            query += " WHERE key IN (SELECT key FROM run_cells WHERE run_id = ?)"
            args = (run_id,)
        rows = []
        for (key, produced_by, scene, method, params, repeat, status, message, metrics, wall_s, resolved,
             origin, diagnostics, where, robustness) in self.conn.execute(query, args):
            rows.append({"key": key, "run_id": produced_by, "scene": scene, "method": method, "params": params,
                         "repeat": repeat,
                         "status": status, "message": message or "", "metrics": json.loads(metrics) if metrics else {},
                         "wall_s": wall_s, "resolved_params": resolved or "", "method_origin": origin or "",
                         "diagnostics": diagnostics or "", "timed_on": json.loads(where) if where else None,
                         "robustness": json.loads(robustness) if robustness else None})
        return sorted(rows, key=lambda r: (r["scene"], r["method"], r["params"], r["repeat"]))

    @contextmanager
    def _writing(self, what: str):
        """A write SQLite refuses for want of room or permission: one :class:`OutputError` line, not a store
        called unreadable (the transaction is rolled back; every row stored before it is kept)."""
        try:
            yield
        except sqlite3.OperationalError as exc:
            if not getattr(exc, "sqlite_errorname", "").startswith(WRITE_ERRORS):
                raise
            raise OutputError(f"cannot store {what} in {self.path}: {exc} (the disk may be full or the folder "
                              "read-only); everything stored before it is kept") from None

    def write_optimum(self, scene: str, scene_digest: str, optimum, seconds: float) -> None:
        """Store a scene's best achievable trajectory for one objective (``redbench.analysis.best_achievable``),
        replacing an earlier one; a store that cannot be written raises :class:`OutputError` (what it held kept)."""
        with self._writing(f"the optimum of {scene}"), self.conn:
            self.conn.execute(
                "INSERT OR REPLACE INTO optima (scene, objective, scene_digest, value, grid, bound, q, clearance, h, "
                "joints, limits_source, seconds) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (scene, optimum.objective, scene_digest, optimum.value, optimum.grid, optimum.bound,
                 *(np.ascontiguousarray(a, "<f8").tobytes() for a in (optimum.q, optimum.clearance, optimum.h)),
                 int(optimum.q.shape[1]) if optimum.q.ndim == 2 else 0,
                 optimum.limits_source, seconds))

    def delete_optimum(self, scene: str, objective: str) -> None:
        """Remove a scene's stored optimum for one objective (one that no longer exists)."""
        with self.conn:
            self.conn.execute("DELETE FROM optima WHERE scene = ? AND objective = ?", (scene, objective))

    def optima(self) -> list[dict]:
        """Every stored optimum: scene, objective, value, grid, bound, q (N+1 × nq), clearance and H_v per
        sample, where its velocity limits come from, the seconds it took; [] for a store without any."""
        if "optima" not in self.tables:
            return []
        rows = []
        for (scene, objective, digest, value, grid, bound, q, clearance, h, joints, source,
             seconds) in self.conn.execute("SELECT scene, objective, scene_digest, value, grid, bound, q, clearance, "
                                           "h, joints, limits_source, seconds FROM optima ORDER BY scene, objective"):
            flat = np.frombuffer(q, "<f8")
            rows.append({"scene": scene, "objective": objective, "scene_digest": digest, "value": value,
                         "grid": grid, "bound": bound, "q": flat.reshape(-1, joints) if joints else flat,
                         "clearance": np.frombuffer(clearance, "<f8"), "h": np.frombuffer(h, "<f8"),
                         "limits_source": source, "seconds": seconds})
        return rows

    def series_keys(self) -> set[str]:
        """The keys of every cell with a stored series (either table)."""
        keys: set[str] = set()
        for table in ("cell_series", "series"):
            if table in self.tables:
                keys |= {row[0] for row in self.conn.execute(f"SELECT DISTINCT key FROM {table}")}
        return keys

    def series(self, key: str) -> Series | None:
        """A cell's stored series, or None (a cell that did not finish ok has none)."""
        if "cell_series" in self.tables:
            row = self.conn.execute(f"SELECT samples, joints, {', '.join(self.series_columns)} FROM cell_series "
                                    "WHERE key = ?", (key,)).fetchone()
            if row is not None:
                n, joints, *blobs = row
                columns = {c: None if b is None else np.frombuffer(b, dtype="<i8" if c == "contacts" else "<f8").copy()
                           for c, b in zip(SERIES_COLUMNS, blobs)}
                for c, width in (("q", joints), ("target", 3), ("end_point", 3)):
                    columns[c] = columns[c].reshape(n, width)
                return Series(**columns)
        return self._per_sample_series(key)

    def _per_sample_series(self, key: str) -> Series | None:
        """A series in the per-sample ``series`` table of stores written before ``cell_series``."""
        rows = self.conn.execute("SELECT t, q, target, end_point, d_min, clearance, h, contacts, step_s FROM series "
                                 "WHERE key = ? ORDER BY step", (key,)).fetchall()
        if not rows:
            return None
        cols = list(zip(*rows))
        arr = lambda i: np.array([_vector(v) for v in cols[i]])  # noqa: E731
        return Series(t=np.array(cols[0]), q=arr(1), target=arr(2), end_point=arr(3), d_min=np.array(cols[4]),
                      clearance=np.array(cols[5]), h=np.array(cols[6]), contacts=np.array(cols[7]),
                      step_s=np.array(cols[8]))

    def integrity(self) -> str:
        return self.conn.execute("PRAGMA integrity_check").fetchone()[0]


def _vector(value) -> np.ndarray:
    """A stored vector: little-endian float64 bytes, or JSON text in stores written before."""
    return np.frombuffer(value, dtype="<f8") if isinstance(value, bytes) else np.array(json.loads(value))


def _open_readonly(path: Path) -> sqlite3.Connection:
    """A read-only connection; a store in a read-only folder (no -shm file can be made) is opened
    as immutable."""
    if not path.is_file():
        raise RedbenchError(f"no results store at {path}")
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True, timeout=60)
        conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        return conn
    except sqlite3.OperationalError:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?immutable=1", uri=True)
        conn.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()
        return conn
