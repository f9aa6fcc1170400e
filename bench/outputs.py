"""Outputs (reports, sites, exports, records) written whole or not at all, and one line when they cannot be.

May import: ``redbench.errors`` only.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from redbench.errors import OutputError


@contextmanager
def writing(what: str, path: object, kept: str) -> Iterator[None]:
    """Within the block, an :class:`OSError` becomes one :class:`OutputError` line naming ``what`` is written,
    ``path``, the cause and ``kept``: what was left as it was (the store, an earlier report)."""
    try:
        yield
    except OSError as exc:
        raise OutputError(f"cannot write {what} {path}: {exc.strerror or exc}; {kept}") from None


def write_atomically(path: str | Path, write: Callable[[Path], object]) -> None:
    """``write(partial)`` to a file beside ``path``, then rename it over ``path``: a full disk or an interrupt
    leaves the earlier file whole, never a truncated one (the partial file is removed)."""
    path = Path(path)
    partial = path.with_name(f".{path.name}.partial")
    try:
        write(partial)
        os.replace(partial, path)
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
