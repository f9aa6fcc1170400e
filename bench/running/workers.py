"""Worker processes the runner manages itself, so that no cell can take the run down with it.

Each worker is a forked process that runs cells one at a time (``run_cell``) and sends each result
back through a pipe. The runner watches every busy worker:

* a cell still running at its hard deadline (``timeout`` plus a grace of 1 s + 10 %: a step that
  never returns, a scene that never loads) becomes ``timeout``; its worker is killed and replaced;
* a worker that dies (``os._exit``, a segfault) turns its cell into ``crashed`` with the exit
  code or signal; a new worker takes its place and the run goes on.

Workers ignore SIGINT (Ctrl-C is the runner's) and ask the kernel to kill them when the runner
dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)``), so a SIGKILL of the runner leaves none behind; on
SIGTERM or Ctrl-C the runner kills them itself.
"""

from __future__ import annotations

import faulthandler
import multiprocessing as mp
import os
import signal
import time
from collections.abc import Iterator
from multiprocessing.connection import wait

from redbench.running.cell import CellResult, run_cell
from redbench.running.lifetime import die_with_parent
from redbench.running.matrix import Cell

GRACE_S = 1.0
GRACE_FRACTION = 0.1


def hard_deadline(timeout: float | None) -> float | None:
    """Seconds after which a cell's worker is killed: the timeout plus a grace, so the cell's own
    check between steps (a cleaner message) fires first when it can."""
    return None if timeout is None else timeout + GRACE_S + GRACE_FRACTION * timeout


def _worker_main(conn, parent_pid: int) -> None:
    die_with_parent()
    faulthandler.disable()  # a segfault is reported as the cell's status, not as a dump on the run's stderr
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            break
        if message is None:
            break
        cell, timeout = message
        conn.send(run_cell(cell, timeout))


def describe_exit(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class _Worker:
    def __init__(self, context):
        parent, child = context.Pipe()
        self.process = context.Process(target=_worker_main, args=(child, os.getpid()), daemon=True)
        self.process.start()
        child.close()
        self.conn = parent
        self.cell: Cell | None = None
        self.started = 0.0

    def assign(self, cell: Cell, timeout: float | None) -> None:
        self.cell, self.started = cell, time.monotonic()
        self.conn.send((cell, timeout))

    def stop(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=5)
        self.conn.close()


def run_in_workers(cells: list[Cell], timeout: float | None, workers: int) -> Iterator[tuple[Cell, CellResult]]:
    """Run ``cells`` on ``workers`` managed processes; yields (cell, result) as each finishes."""
    context = mp.get_context("fork")
    pending = list(reversed(cells))
    pool = [_Worker(context) for _ in range(min(workers, max(1, len(cells))))]
    limit = hard_deadline(timeout)
    try:
        while pending or any(w.cell is not None for w in pool):
            for worker in pool:
                if worker.cell is None and pending:
                    worker.assign(pending.pop(), timeout)
            busy = [w for w in pool if w.cell is not None]
            now = time.monotonic()
            wait_for = None if limit is None else max(0.0, min(w.started + limit - now for w in busy))
            ready = set(wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout=wait_for))
            for i, worker in enumerate(pool):
                cell = worker.cell
                if cell is None:
                    continue
                result = None
                if worker.conn in ready:
                    try:
                        result = worker.conn.recv()
                    except (EOFError, OSError):
                        result = None
                if result is not None:
                    worker.cell = None
                    yield cell, result
                    continue
                elapsed = time.monotonic() - worker.started
                if worker.process.sentinel in ready or worker.conn in ready:
                    worker.process.join(timeout=5)
                    message = f"the worker process died ({describe_exit(worker.process.exitcode)}) running this cell"
                    result = CellResult(cell.key, "crashed", message, None, None, elapsed)
                elif limit is not None and elapsed >= limit:
                    message = (f"cell did not finish within its time limit ({timeout:g} s; a step that never returns "
                               f"or a load that never ends); its worker was killed after {elapsed:.3g} s")
                    result = CellResult(cell.key, "timeout", message, None, None, elapsed)
                else:
                    continue
                worker.cell = None
                worker.stop()
                pool[i] = _Worker(context)
                yield cell, result
        for worker in pool:
            try:
                worker.conn.send(None)
            except OSError:
                pass
    finally:
        for worker in pool:
            worker.stop()
