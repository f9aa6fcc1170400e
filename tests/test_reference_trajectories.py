"""Every built-in method on every built-in scene gives the configurations stored in
tests/reference/trajectories.npz (written by tests/reference/make_trajectories.py before the
optimisations of the step code) to 1e-12: a faster step is the same step."""

import numpy as np
import pytest

from tests.reference.make_trajectories import OUT, reference_trajectories

STORED = dict(np.load(OUT))


@pytest.fixture(scope="module")
def fresh():
    return reference_trajectories()


def test_the_same_cells_are_covered(fresh):
    assert set(fresh) == set(STORED) and len(STORED) >= 30


@pytest.mark.parametrize("cell", sorted(STORED))
def test_trajectory_equals_the_reference(fresh, cell):
    np.testing.assert_allclose(fresh[cell], STORED[cell], rtol=0, atol=1e-12, err_msg=cell)
