"""One arithmetic on every x86-64 machine: the BLAS kernel family fixed before numpy loads.

numpy's and scipy's bundled OpenBLAS are built with ``DYNAMIC_ARCH``: each picks its kernels by the CPU it
finds (SkylakeX on an AVX-512 machine, Haswell or Zen on others). Kernels of different families sum in other
orders, so the same code gives trajectories that differ in the last bits (up to 1.4e-9 rad after a few
hundred steps of the iiwa's GPM), and a method that decides at a boundary (a sign, a branch, an active
constraint) may then take another way. The suite computes with one family on every x86-64 machine:
``OPENBLAS_CORETYPE=Haswell`` (AVX2 and FMA3, which every x86-64 CPU of the last decade has), set when
``redbench`` is imported, before it imports numpy. Worker processes, Dask's local workers and the tests
inherit it. A value already in the environment is kept (it is how a second machine is imitated) and
recorded with every run, as is the family OpenBLAS actually runs (threadpoolctl).

Measured on one machine (an AMD EPYC with AVX-512, whose OpenBLAS picks SkylakeX by itself): the kernel family
changes 49 of the 65 reference trajectories, by up to 1.43e-9 rad; numpy's own SIMD loops
(``NPY_DISABLE_CPU_FEATURES``) change none; glibc's libm without its FMA variants
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``, as on a CPU older than any that runs Haswell kernels) moves 23
by up to 4.1e-12 rad. A family's draw places obstacles through a finite difference of the path, which turns a
kernel's last bits into 1e-10 m of an obstacle's centre, so drawn instances are cached per kernel family too.
"""

from __future__ import annotations

import os
import platform
import sys

KERNEL_VARIABLE = "OPENBLAS_CORETYPE"
KERNEL_FAMILY = "Haswell"
X86_64 = ("x86_64", "amd64")


def fix_kernel_family() -> None:
    """Set ``OPENBLAS_CORETYPE`` to :data:`KERNEL_FAMILY` on x86-64 unless the environment sets it or numpy
    (and so OpenBLAS) is loaded already: OpenBLAS reads it once, when it loads."""
    if platform.machine().lower() in X86_64 and KERNEL_VARIABLE not in os.environ and "numpy" not in sys.modules:
        os.environ[KERNEL_VARIABLE] = KERNEL_FAMILY


def blas_kernels() -> list[str]:
    """The kernel family each loaded OpenBLAS runs (threadpoolctl's ``architecture``), sorted, distinct."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return []
    return sorted({str(info.get("architecture")) for info in threadpool_info()
                   if info.get("internal_api") == "openblas"})


def arithmetic() -> dict:
    """What a run computed with: the kernel family asked for (``OPENBLAS_CORETYPE``, None if unset), the
    families OpenBLAS runs, and whether they are the suite's fixed one."""
    import numpy  # noqa: F401  (loads OpenBLAS, so threadpoolctl sees it)
    import scipy.linalg  # noqa: F401  (scipy's own OpenBLAS)

    kernels = blas_kernels()
    return {"openblas_coretype": os.environ.get(KERNEL_VARIABLE), "kernels": kernels,
            "fixed_family": kernels == [KERNEL_FAMILY]}
