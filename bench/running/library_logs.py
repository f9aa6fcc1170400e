"""Library logs where they belong: what Drake and toppra log (pydrake sends Drake's C++ log to Python's ``drake``
logger) is kept off the run's terminal and counted per cell instead (``library_log_warnings`` in the cell's
diagnostics: a URDF element Drake ignores, a re-expressed inertia, a failed solve); ``redbench run --verbose``
(``REDBENCH_VERBOSE=1`` in the workers) lets them through as well.

May import: the standard library only.
"""

from __future__ import annotations

import logging
import os

LIBRARY_LOGGERS = ("drake", "toppra")
VERBOSE_ENV = "REDBENCH_VERBOSE"


class LibraryLogCount(logging.Handler):
    """Counts the WARNING-or-worse records the libraries log while installed (``with count: ...``)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.count = 0

    def emit(self, record: logging.LogRecord) -> None:
        self.count += 1

    def __enter__(self) -> LibraryLogCount:
        for name in LIBRARY_LOGGERS:
            logging.getLogger(name).addHandler(self)
        return self

    def __exit__(self, *exc) -> None:
        for name in LIBRARY_LOGGERS:
            logging.getLogger(name).removeHandler(self)


_quiet = False


def quiet_library_logs() -> None:
    """Once per process: the libraries' loggers stop at WARNING (Drake's C++ INFO lines, such as "Allocating
    contexts", are then not even formatted) and, unless ``REDBENCH_VERBOSE`` is set, reach no terminal (no
    propagation to the root logger, whose last-resort handler would print them); handlers the suite installs on
    them (counts, failure watches) still see every record."""
    global _quiet
    if _quiet:
        return
    verbose = os.environ.get(VERBOSE_ENV, "") not in ("", "0")
    for name in LIBRARY_LOGGERS:
        logger = logging.getLogger(name)
        logger.setLevel(logging.INFO if verbose else logging.WARNING)
        logger.propagate = verbose
        if not verbose:
            logger.addHandler(logging.NullHandler())
    _quiet = True
