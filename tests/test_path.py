import math

import numpy as np
import pytest

from redbench.problem.catalog import load_problem
from tests.handcalc import fk_3r_joints


def test_paper_s1_samples_are_equal_parts_of_the_line():
    problem = load_problem("paper-s1")
    w0 = fk_3r_joints([math.pi / 6, math.pi / 6, math.pi / 2])[-1]
    w1 = np.array([0.1466, 0.010])
    expected = [w0 + (w1 - w0) * i / 10 for i in range(11)]
    np.testing.assert_allclose(problem.samples.points[:, :2], expected, atol=1e-15)
    np.testing.assert_allclose(problem.samples.times, np.linspace(0, 1, 11))


def test_resampling_at_a_method_period():
    problem = load_problem("paper-s2")
    fine = problem.samples_at(0.01)
    assert len(fine) == 201 and fine.period == pytest.approx(0.01)
    np.testing.assert_allclose(fine.points[::10], problem.samples.points, atol=1e-15)


def test_window_path_is_a_quarter_arc_then_a_vertical_line_at_uniform_speed():
    problem = load_problem("window")
    path = problem.path
    arc_length = math.pi / 2 * 0.3
    assert path.length == pytest.approx(arc_length + 0.3, abs=1e-4)  # W0 is 0.03 mm off the axis
    dense = path.samples(400)
    steps = np.linalg.norm(np.diff(dense.points, axis=0), axis=1)
    # uniform speed: equal chord lengths (chords of the arc are shorter than its arcs by < 1e-6)
    np.testing.assert_allclose(steps, path.length / 400, rtol=1e-4)
    on_arc = dense.points[dense.times <= arc_length / path.length * path.duration]
    np.testing.assert_allclose(np.linalg.norm(on_arc[:, :2] - [0.0, 0.9], axis=1), 0.3, atol=1e-4)
    np.testing.assert_allclose(path.end[:2], [0.3, 0.6], atol=1e-4)
