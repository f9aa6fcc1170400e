"""Every built-in method on every built-in scene gives the configurations stored in
tests/reference/trajectories.npz (written by tests/reference/make_trajectories.py under the suite's fixed BLAS
kernel family, ``redbench.arithmetic``): a faster step is the same step.

Under the fixed family the trajectories agree to 1e-12 rad (the same instructions give the same bits on every
x86-64 CPU). Under another family (the second machine imitated in ``scripts/test``,
``OPENBLAS_CORETYPE=Sandybridge``) they agree to ``OTHER_FAMILY_ATOL``: the spread measured over the 65 cells
under SkylakeX, Sandybridge, Prescott and Zen kernels against Haswell's was at most 1.43e-9 rad (iiwa-pose/gpm
under SkylakeX; 8.9e-12 under Sandybridge; Zen's kernels are Haswell's, bit for bit), and the Jaco2's 5 cells added
since move by at most 2.7e-13 rad under SkylakeX, Sandybridge and Prescott; numpy's SIMD loops
(``NPY_DISABLE_CPU_FEATURES``) change nothing, and glibc's libm without its FMA variants
(``GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA``, a CPU older than any that runs Haswell kernels) moves 23 cells by
at most 4.1e-12 rad. The tolerance is 14 times the largest."""

import numpy as np
import pytest

from redbench.arithmetic import arithmetic
from tests.reference.make_trajectories import OUT, reference_trajectories

STORED = dict(np.load(OUT))
MEASURED_SPREAD = 1.43e-9  # rad: the largest difference between kernel families over the 70 cells
OTHER_FAMILY_ATOL = 2e-8  # rad: 14 × MEASURED_SPREAD
FIXED_FAMILY_ATOL = 1e-12


@pytest.fixture(scope="module")
def fresh():
    return reference_trajectories()


def test_the_same_cells_are_covered(fresh):
    assert set(fresh) == set(STORED) and len(STORED) >= 30


@pytest.mark.reproduction
@pytest.mark.parametrize("cell", sorted(STORED))
def test_trajectory_equals_the_reference(fresh, cell):
    atol = FIXED_FAMILY_ATOL if arithmetic()["fixed_family"] else OTHER_FAMILY_ATOL
    np.testing.assert_allclose(fresh[cell], STORED[cell], rtol=0, atol=atol, err_msg=cell)
