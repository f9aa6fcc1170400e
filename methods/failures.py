"""A library's own failure signals, counted per cell (``Method.diagnostics``) where the library's documented
behaviour is to go on rather than raise.

Which rule applies to which peer (docs/methods.md, "A library's own failure signals"):

* pink and mink raise when their QP is infeasible or the solver fails: the cell is ``failed`` at that sample
  with the library's words (``MethodFailure``);
* the QP IK's solver (daqp) returns no solution: at a sub-step of the fixed rule the cell is ``failed``; in the
  corrected rule a first QP without a solution takes the sample again with the fixed sub-steps and a
  correction QP without one ends the corrections (the rule's documented fallbacks), each counted
  (``library_failures``);
* Drake's ``DoDifferentialInverseKinematics`` returns a status: ``kNoSolution`` fails the cell, ``kStuck``
  integrates the velocity returned as Drake's own integrator does and is counted (``library_failures``);
* Drake's ``DifferentialInverseKinematicsSystem`` logs "QP failed to solve, returning zero velocity" and holds
  still, its documented behaviour: the cell goes on, each such sub-step counted (``library_failures``, the time
  of the first in ``first_library_failure_s``), shown beside the cell's metrics in every table;
* Drake's ``InverseKinematics`` (SNOPT, IPOPT) returns a ``SolutionResult``: anything but success fails the cell.
"""

from __future__ import annotations

import logging
import math


class LibraryFailures:
    """Sub-steps at which a library reported that its solve failed while the method went on as the library
    documents; ``first_s`` the time (s) of the first, ``words`` its message."""

    def __init__(self) -> None:
        self.count, self.first_s, self.words = 0, math.nan, ""

    def record(self, t: float, words: str) -> None:
        if not self.count:
            self.first_s, self.words = t, words
        self.count += 1

    def diagnostics(self) -> dict[str, float]:
        """``library_failures`` and, where there was one, ``first_library_failure_s``."""
        out = {"library_failures": float(self.count)}
        if self.count:
            out["first_library_failure_s"] = float(self.first_s)
        return out


class DrakeLogWatch(logging.Handler):
    """Collects the messages Drake logs (pydrake sends its log to Python's ``drake`` logger) that start with
    ``prefix`` while installed: ``with watch: ...`` then ``watch.take()``."""

    def __init__(self, prefix: str):
        super().__init__(logging.WARNING)
        self.prefix, self.messages = prefix, []

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        if message.startswith(self.prefix):
            self.messages.append(message)

    def __enter__(self) -> DrakeLogWatch:
        logging.getLogger("drake").addHandler(self)
        return self

    def __exit__(self, *exc) -> None:
        logging.getLogger("drake").removeHandler(self)

    def take(self) -> list[str]:
        """The messages collected since the last call."""
        out, self.messages = self.messages, []
        return out
