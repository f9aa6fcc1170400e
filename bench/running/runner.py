"""The runner: expand a matrix, run the cells not yet stored, store each as it finishes.

Executors: ``local`` runs cells on ``--workers N`` worker processes managed here
(``workers.py``: a stuck or dying cell costs its worker, never the run); ``inline`` runs them in
this process (for debugging and profiling); ``dask`` submits to a Dask distributed scheduler
(``--scheduler ADDRESS``) or, without an address, to a ``LocalCluster`` of N single-threaded
worker processes. The same ``run_cell`` runs everywhere, so results do not depend on the
executor (timings do). Ctrl-C or SIGTERM stops the run with every finished cell stored and no
worker left behind; one run at a time may write a results folder (a lock file).
"""

from __future__ import annotations

import math
import os
import signal
import sqlite3
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from redbench.errors import RedbenchError
from redbench.outputs import writing
from redbench.running.cell import CellResult, run_cell
from redbench.running.lifetime import Terminated, raise_terminated
from redbench.running.matrix import Cell, Matrix
from redbench.running.store import Store
from redbench.running.version import environment
from redbench.running.workers import hard_deadline, run_in_workers

EXECUTORS = ("local", "inline", "dask")
RERUN = ("failed", "all")


@dataclass
class RunSummary:
    directory: Path
    total: int
    ran: int
    skipped_stored: int
    failures: int
    interrupted: bool
    crashed: int = 0
    signal: str | None = None  # "SIGINT" or "SIGTERM" when interrupted


def select_cells(matrix: Matrix, stored: dict[str, str], rerun: str | None) -> list[Cell]:
    """The cells to run: not yet stored; with ``rerun="failed"`` also every non-ok cell;
    with ``rerun="all"`` every cell."""
    if rerun == "all":
        return list(matrix.cells)
    return [c for c in matrix.cells if c.key not in stored or (rerun == "failed" and stored[c.key] != "ok")]


def max_workers() -> int:
    """The processors this process may use (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int) -> int:
    """``workers`` if it is at least 1, capped at the processors available (a note says so)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise RedbenchError(f"--workers must be a positive integer, got {workers!r}")
    cap = max_workers()
    if workers > cap:
        print(f"redbench: --workers {workers} capped at {cap} (the processors available)", file=sys.stderr)
    return min(workers, cap)


def _inline(cells: list[Cell], timeout: float | None) -> Iterator[tuple[Cell, CellResult]]:
    for cell in cells:
        yield cell, run_cell(cell, timeout)


DASK_BATCH = 32  # cells per Dask task: a task's round trip costs about what a small cell does
DASK_BATCH_TIMED_OUT = 8  # with --timeout: a hang is isolated after at most this many cells' limits


def _batches(cells: list[Cell], workers: int, timeout: float | None = None) -> list[tuple[Cell, ...]]:
    """Consecutive cells (the matrix's order keeps a scene's cells together, so a worker loads its problem
    once) in batches of up to ``DASK_BATCH`` (``DASK_BATCH_TIMED_OUT`` with a time limit, whose batch deadline is
    the limit times its cells), smaller where there are few cells per worker."""
    largest = DASK_BATCH if not timeout else DASK_BATCH_TIMED_OUT
    size = max(1, min(largest, len(cells) // (4 * max(1, workers))))
    return [tuple(cells[i:i + size]) for i in range(0, len(cells), size)]


def _dask(cells: list[Cell], timeout: float | None, workers: int, scheduler: str | None
          ) -> Iterator[tuple[Cell, CellResult]]:
    """Cells as Dask tasks, one task at a time per worker, each task a batch of consecutive cells
    (``run_cells``): each is handed to an idle worker, so its cells' deadlines count from their start. A
    task past its hard deadline (one cell's, times the batch's cells) is cancelled and its worker
    restarted; a batch that timed out or whose worker died is run again cell by cell, so the cell that
    hangs is ``timeout`` and the one that kills its worker ``crashed`` (a LocalCluster does not retry a
    task; an external scheduler's ``allowed-failures`` decides), and the others their own results. A cell whose
    own task failed is run once more before it is ``crashed``: a worker can die under it of another cell's
    fault."""
    import dask
    from dask.distributed import Client, LocalCluster, wait

    from redbench.running.cell import run_cells

    cluster = None
    try:
        if scheduler:
            client = Client(scheduler, timeout=10)
        else:
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                client = Client(cluster)
    except Exception as exc:  # unreachable, refused, or something that is not a Dask scheduler answering
        if cluster is not None:
            cluster.close()
        raise RedbenchError(f"cannot reach the Dask scheduler {scheduler or '(local)'}: {type(exc).__name__}: "
                            f"{str(exc)[:200]}") from None
    limit = hard_deadline(timeout)
    pending = list(reversed(_batches(cells, len(client.scheduler_info()["workers"]) or workers, timeout)))
    running: dict = {}  # future -> (batch, worker address, start)
    retried: set[str] = set()  # cells whose task failed once on its own (run again before they are "crashed")
    submitted = 0
    try:
        while pending or running:
            busy = {address for _, address, _ in running.values()}
            idle = [a for a in client.scheduler_info()["workers"] if a not in busy]
            if not idle and not running:
                client.wait_for_workers(1, timeout=120)
                continue
            for address in idle:
                if not pending:
                    break
                batch = pending.pop()
                submitted += 1
                future = client.submit(run_cells, batch, timeout, key=f"cells-{batch[0].key}-{submitted}", pure=False,
                                       workers=[address], allow_other_workers=True)
                running[future] = (batch, address, time.monotonic())
            try:
                done = wait(list(running), timeout=0.1, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            for future in done:
                batch, _, start = running.pop(future)
                try:
                    results = future.result()
                except Exception as exc:
                    if len(batch) > 1:  # find the cell that failed the task: run them one by one
                        pending += [(cell,) for cell in reversed(batch)]
                        continue
                    if batch[0].key not in retried:  # its worker may have died of another cell: once more
                        retried.add(batch[0].key)
                        pending.append(batch)
                        continue
                    yield batch[0], CellResult(batch[0].key, "crashed", f"the Dask worker died or the task failed "
                                               f"(twice): {type(exc).__name__}: {exc}", None, None,
                                               time.monotonic() - start)
                    continue
                yield from zip(batch, results)
            now = time.monotonic()
            for future, (batch, address, start) in list(running.items()):
                if limit is None or now - start < limit * len(batch):
                    continue
                del running[future]
                future.cancel()
                try:
                    client.restart_workers([address], raise_for_error=False)
                except KeyError:  # the worker is gone already (it died; Dask started another)
                    pass
                if len(batch) > 1:
                    pending += [(cell,) for cell in reversed(batch)]
                    continue
                message = (f"cell did not finish within its time limit ({timeout:g} s); its Dask worker was "
                           f"restarted after {now - start:.3g} s")
                yield batch[0], CellResult(batch[0].key, "timeout", message, None, None, now - start)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


class _FolderLock:
    """An exclusive lock on ``DIR/.redbench.lock`` for the duration of a run (``fcntl.flock``): a second
    run on the same folder is refused at once instead of computing every cell twice."""

    def __init__(self, directory: Path):
        self.path = directory / ".redbench.lock"

    def __enter__(self):
        import fcntl

        try:
            self.file = open(self.path, "a+")  # noqa: SIM115 (held for the whole run)
        except OSError as exc:
            raise RedbenchError(f"cannot write to {self.path.parent}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(self.file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.file.seek(0)
            holder = self.file.read().strip() or "another process"
            self.file.close()
            raise RedbenchError(f"{self.path.parent} is being written by another redbench run ({holder}); wait "
                                f"for it to finish or give another --out") from None
        with writing("the run's lock file", self.path, "the store is unchanged"):
            self.file.seek(0)
            self.file.truncate()
            self.file.write(f"pid {os.getpid()}")
            self.file.flush()
        return self

    def __exit__(self, *exc) -> None:
        self.file.close()


def _summaries(matrix: Matrix) -> tuple[dict[str, str], dict[str, list[str]], dict[str, list]]:
    """Each method's one-line summary (what it does and, for a peer, what it cannot express), where a
    peer's set-up departs from its library's defaults and why (``Method.departures``), and a method's
    like-for-like row (``Method.like_for_like``)."""
    from redbench.method.registry import method_sources

    try:
        sources, _ = method_sources(matrix.plugins)
    except RedbenchError:
        return {}, {}, {}
    classes = {c.method: sources[c.method].cls for c in matrix.cells if c.method in sources}
    return ({m: cls.summary for m, cls in classes.items()},
            {m: list(cls.departures) for m, cls in classes.items() if getattr(cls, "departures", ())},
            {m: list(cls.like_for_like) for m, cls in classes.items() if getattr(cls, "like_for_like", None)})


def run_matrix(matrix: Matrix, out: str | Path, *, workers: int = 1, executor: str = "local",
               scheduler: str | None = None, rerun: str | None = None, timeout: float | None = None,
               progress: bool = True, on_result: Callable[[Cell, CellResult], None] | None = None) -> RunSummary:
    """Run every cell of ``matrix`` not yet in the store at ``out``; returns a summary.

    Executors: ``local`` (worker processes managed here, ``workers`` of them), ``inline`` (this
    process: no protection from a step that never returns or kills its process; for debugging),
    ``dask``. A store write that fails stops the run at once with a :class:`RedbenchError`; the
    cells stored before it are kept."""
    if executor not in EXECUTORS:
        raise RedbenchError(f"unknown executor {executor!r}; known: {', '.join(EXECUTORS)}")
    if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
        raise RedbenchError(f"--timeout must be a positive number of seconds, got {timeout!r}")
    workers = check_workers(workers) if executor != "dask" or not scheduler else workers
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RedbenchError(f"--out {out} is a file, not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RedbenchError(f"cannot create the results directory {out}: {exc.strerror or exc}") from None
    with _FolderLock(out):
        return _run_locked(matrix, out, workers, executor, scheduler, rerun, timeout, progress, on_result)


def timing_conditions(workers: int, load: float | None = None, during: float | None = None) -> dict:
    """How busy the machine is for the step times: the 1-minute load average before the run (``load``, read
    now if None) and, once it ended, during it (``during``, which counts the run's own workers), the processors,
    the workers this run adds. Contended when the other work on the machine, ``max(load before, load during −
    workers)``, leaves fewer free processors than the run has workers (half a processor of grace for the
    load average's own noise): ``other + workers > cpus + 0.5``. One worker on two processors at a load of 8.4
    is contended."""
    cpus = max_workers()
    if load is None:
        try:
            load = os.getloadavg()[0]
        except OSError:
            load = 0.0
    other = max(load, (during - workers) if during is not None else 0.0)
    record = {"load_average_1min": round(load, 2), "cpus": cpus, "workers": workers,
              "contended": other + workers > cpus + 0.5}
    if during is not None:
        record["load_average_1min_after"] = round(during, 2)
    return record


def _timing_after(store, run_id: int, env: dict) -> None:
    """The run's timing conditions with the load at its end (``timing_conditions``'s ``during``), stored."""
    try:
        during = os.getloadavg()[0]
    except OSError:
        return
    before = env["timing"]
    env["timing"] = timing_conditions(before["workers"], before["load_average_1min"], during)
    try:
        store.update_environment(run_id, env)
    except sqlite3.Error:
        pass  # the cells are stored; the conditions stay as recorded before the run


def _run_locked(matrix, out, workers, executor, scheduler, rerun, timeout, progress, on_result) -> RunSummary:
    store = Store(out)
    env = environment()
    env["timing"] = timing_conditions(workers if executor != "dask" or not scheduler else 1)
    if env["timing"]["contended"]:
        print(f"redbench: warning: {workers} worker(s) on a machine with {env['timing']['cpus']} processors and a load "
              f"average of {env['timing']['load_average_1min']}: step times may be inflated (recorded with the run)",
              file=sys.stderr)
    env["methods"] = {c.method: c.method_origin for c in matrix.cells}  # built-in, distribution or file
    env["method_summaries"], env["method_departures"], env["method_like_for_like"] = _summaries(matrix)
    env["margins"] = dict(matrix.margins)  # the practical margins the reports of this run use (SI)
    if matrix.confirms:
        env["confirms"] = matrix.confirms  # the exploratory matrix this confirmatory run tests
    if getattr(matrix, "only", None):  # a subset: reports and exports of this run say so
        env["subset"] = {"only": matrix.only, "cells": len(matrix.cells), "matrix_cells": matrix.matrix_cells}
    try:
        stored = store.finished_statuses()
        todo = select_cells(matrix, stored, rerun)
        run_id = store.start_run(matrix, env, matrix.cells)
    except sqlite3.Error as exc:
        store.close()
        raise RedbenchError(f"cannot use the store {store.path}: {exc}") from None
    if executor == "dask":
        results = _dask(todo, timeout, workers, scheduler)
    elif executor == "inline":
        results = _inline(todo, timeout)
    else:
        results = run_in_workers(todo, timeout, workers)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        # on a terminal the bar redraws in place; into a file or a pipe (CI logs) it writes a line every 30 s
        # at most instead of one per cell
        tty = sys.stderr.isatty()
        bar = tqdm(total=len(todo), unit="cell", file=sys.stderr, dynamic_ncols=True, mininterval=0.1 if tty else 30.0,
                   maxinterval=10.0 if tty else 60.0)
    ran = failures = crashed = 0
    interrupted, caught = False, None
    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        for cell, result in results:
            try:
                store.write(run_id, cell, result, env["code_version"])
            except (sqlite3.Error, OSError) as exc:
                raise RedbenchError(f"cannot store cell {cell.id} in {store.path}: {exc}; stopped there, the "
                                    f"{ran} cells stored before it are kept") from None
            ran += 1
            failures += result.status not in ("ok", "skipped")
            crashed += result.status == "crashed"
            if on_result:
                on_result(cell, result)
            if bar:
                bar.set_postfix(failures=failures, last=cell.id[:40], refresh=False)
                bar.update(1)
    except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM as lifetime.Terminated
        interrupted, caught = True, "SIGTERM" if isinstance(exc, Terminated) else "SIGINT"
    finally:
        signal.signal(signal.SIGTERM, previous)
        results.close()
        if bar:
            bar.close()
        if ran:
            _timing_after(store, run_id, env)
        store.close()
    return RunSummary(out, len(matrix.cells), ran, len(matrix.cells) - len(todo), failures, interrupted, crashed,
                      caught)
