"""Child processes that end with their parent: the kernel's parent-death signal, and a SIGTERM that stops the
parent as Ctrl-C does.

May import: the standard library only (a spawned worker's initializer imports this module and nothing more).
"""

from __future__ import annotations

import ctypes
import signal
from contextlib import contextmanager

PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Linux: have the kernel send SIGKILL to this process when its parent dies (a SIGKILL of the parent then
    leaves no worker behind); elsewhere the parent's own clean-up still applies."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass


def pool_worker_start() -> None:
    """A process pool's initializer: die with the parent, and leave Ctrl-C (sent to the whole process group) to
    the parent, which stops the pool itself."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: unwinds as Ctrl-C does (a KeyboardInterrupt), so every ``finally`` runs and the pool's
    workers are stopped; the command then exits 143 (128 + SIGTERM) instead of 130."""


def raise_terminated(signum, frame):
    """A SIGTERM handler: raise :class:`Terminated`."""
    raise Terminated()


@contextmanager
def sigterm_as_interrupt():
    """Within the block, SIGTERM raises :class:`Terminated`; the previous handler is restored after it."""
    previous = signal.signal(signal.SIGTERM, raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
