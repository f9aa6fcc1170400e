"""Loaded by pytest before any test module: ``redbench`` first, so the suite's BLAS kernel family
(``redbench.arithmetic``) is fixed before numpy loads, as in the ``redbench`` command and its workers."""

import redbench  # noqa: F401  (first: sets OPENBLAS_CORETYPE before numpy loads)
from redbench.arithmetic import KERNEL_VARIABLE, blas_kernels


def pytest_report_header(config):
    import os

    import numpy  # noqa: F401

    return f"BLAS kernel family: {', '.join(blas_kernels())} ({KERNEL_VARIABLE}={os.environ.get(KERNEL_VARIABLE)})"
