"""The runner: expand a matrix, run the cells not yet stored, store each as it finishes.

Executors: ``local`` with one worker runs cells in this process; with ``--workers N > 1`` a
process pool; ``dask`` submits to a Dask distributed scheduler (``--scheduler ADDRESS``) or,
without an address, to a ``LocalCluster`` of N single-threaded worker processes. The same
``run_cell`` runs everywhere, so results do not depend on the executor (timings do).
Ctrl-C cancels what is pending; every finished cell is already stored.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from redbench.running.cell import CellResult, run_cell
from redbench.running.matrix import Cell, Matrix
from redbench.running.store import Store
from redbench.running.version import environment

EXECUTORS = ("local", "dask")
RERUN = ("failed", "all")


@dataclass
class RunSummary:
    directory: Path
    total: int
    ran: int
    skipped_stored: int
    failures: int
    interrupted: bool


def select_cells(matrix: Matrix, stored: dict[str, str], rerun: str | None) -> list[Cell]:
    """The cells to run: not yet stored; with ``rerun="failed"`` also every non-ok cell;
    with ``rerun="all"`` every cell."""
    if rerun == "all":
        return list(matrix.cells)
    return [c for c in matrix.cells if c.key not in stored or (rerun == "failed" and stored[c.key] != "ok")]


def _local(cells: list[Cell], timeout: float | None) -> Iterator[tuple[Cell, CellResult]]:
    for cell in cells:
        yield cell, run_cell(cell, timeout)


def _pool(cells: list[Cell], timeout: float | None, workers: int) -> Iterator[tuple[Cell, CellResult]]:
    # Workers ignore SIGINT: Ctrl-C is handled here, so an interrupted cell is never stored.
    pool = ProcessPoolExecutor(max_workers=workers, initializer=signal.signal, initargs=(signal.SIGINT, signal.SIG_IGN))
    futures = {pool.submit(run_cell, cell, timeout): cell for cell in cells}
    try:
        for future in as_completed(futures):
            cell = futures[future]
            try:
                yield cell, future.result()
            except Exception as exc:  # the worker process died
                message = f"worker died: {type(exc).__name__}: {exc}"
                yield cell, CellResult(cell.key, "crashed", message, None, None, 0.0)
    finally:
        for future in futures:
            future.cancel()
        pool.shutdown(wait=True, cancel_futures=True)


def _dask(cells: list[Cell], timeout: float | None, workers: int, scheduler: str | None
          ) -> Iterator[tuple[Cell, CellResult]]:
    from dask.distributed import Client, LocalCluster
    from dask.distributed import as_completed as dask_completed

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        futures = {client.submit(run_cell, cell, timeout, key=f"cell-{cell.key}", pure=False): cell for cell in cells}
        for future in dask_completed(list(futures)):
            cell = futures[future]
            try:
                yield cell, future.result()
            except Exception as exc:
                yield cell, CellResult(cell.key, "crashed", f"dask task failed: {type(exc).__name__}: {exc}", None,
                                       None, 0.0)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_matrix(matrix: Matrix, out: str | Path, *, workers: int = 1, executor: str = "local",
               scheduler: str | None = None, rerun: str | None = None, timeout: float | None = None,
               progress: bool = True, on_result: Callable[[Cell, CellResult], None] | None = None) -> RunSummary:
    """Run every cell of ``matrix`` not yet in the store at ``out``; returns a summary."""
    store = Store(out)
    env = environment()
    env["methods"] = {c.method: c.method_origin for c in matrix.cells}  # built-in, distribution or file
    stored = store.finished_statuses()
    todo = select_cells(matrix, stored, rerun)
    run_id = store.start_run(matrix, env, matrix.cells)
    if executor == "dask":
        results = _dask(todo, timeout, max(1, workers), scheduler)
    elif workers > 1:
        results = _pool(todo, timeout, workers)
    else:
        results = _local(todo, timeout)
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="cell", file=sys.stderr, dynamic_ncols=True)
    ran = failures = 0
    interrupted = False
    try:
        for cell, result in results:
            store.write(run_id, cell, result, env["code_version"])
            ran += 1
            failures += result.status not in ("ok", "skipped")
            if on_result:
                on_result(cell, result)
            if bar:
                bar.set_postfix(failures=failures, last=cell.id[:40])
                bar.update(1)
    except KeyboardInterrupt:
        interrupted = True
        results.close()
    finally:
        if bar:
            bar.close()
        store.close()
    return RunSummary(Path(out), len(matrix.cells), ran, len(matrix.cells) - len(todo), failures, interrupted)
