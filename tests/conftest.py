"""Loaded by pytest before any test module: ``redbench`` first, so the suite's BLAS kernel family
(``redbench.arithmetic``) is fixed before numpy loads, as in the ``redbench`` command and its workers."""

import subprocess  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

import redbench  # noqa: F401  (first: sets OPENBLAS_CORETYPE before numpy loads)
from redbench.arithmetic import KERNEL_VARIABLE, blas_kernels  # noqa: E402


def pytest_report_header(config):
    import os

    import numpy  # noqa: F401

    return f"BLAS kernel family: {', '.join(blas_kernels())} ({KERNEL_VARIABLE}={os.environ.get(KERNEL_VARIABLE)})"


@pytest.fixture
def cli(monkeypatch, capsys):
    """The CLI in this process, as a subprocess would report it (exit code, stdout, stderr), for the tests of
    what a command prints on bad input (no signal, pipe or fresh-process behaviour at stake): a plugin folder
    ``path`` is put on the import path for the call's test, ``cwd`` is the working folder of the call."""
    from redbench.cli import main

    def call(*args: str, path: Path | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
        if path is not None:
            monkeypatch.syspath_prepend(str(path))
        if cwd is not None:
            monkeypatch.chdir(cwd)
        capsys.readouterr()
        try:
            code = main(list(args))
        except SystemExit as exc:
            code = exc.code
        out = capsys.readouterr()
        return subprocess.CompletedProcess(list(args), code, out.out, out.err)

    return call
