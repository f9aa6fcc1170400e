"""The certified achievable trajectory (``redbench.analysis.certified_bound``): on the paper's 1-D scenes against the
dynamic programme and the issue's independent 40 000-point figures, its trajectory replayed through Pinocchio's FK
and the harness, the certificate refusing what breaks a limit, and on an xyz task (no 1-D manifold) above the
least-motion start it is optimised from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from redbench.analysis.best_achievable import CLEARANCE_TOLERANCE_M, converged, velocity_limits
from redbench.analysis.certified_bound import EXACT_TRACKING_M, _Task, _tracked_start, certified_bound, certify
from redbench.problem.catalog import load_problem
from redbench.running.cell import harness_series
from redbench.running.simulate import Trajectory

ROOT = Path(__file__).resolve().parents[1]
# the best achievable min clearance after q0 by an independent 40 000-point programme on the reference kinematics
# (issue 41's figures, mm)
INDEPENDENT_AFTER_Q0_MM = {"paper-s1": 3.2575, "paper-s2": 11.0565}


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2"])
def test_on_the_paper_scenes_the_certified_bound_comes_within_the_programmes_bound(scene):
    """The optimiser knows nothing of the 1-D manifold, yet comes within the dynamic programme's bound of its
    optimum after q0 (not below it by more), not above it by more than the programme's 0.1 mm convergence
    tolerance, and within 0.05 µm of the independent 40 000-point figure (given to 0.1 µm)."""
    problem = load_problem(scene)
    optimum = converged(problem, "max_min_clearance_after_q0")
    found = certified_bound(problem)
    assert found.value >= optimum.value - optimum.bound
    assert found.value <= optimum.value + CLEARANCE_TOLERANCE_M
    assert abs(found.value * 1e3 - INDEPENDENT_AFTER_Q0_MM[scene]) < 5e-5 + 1e-9


def test_the_certified_trajectory_tracks_by_pinocchio_fk_and_its_value_is_the_harnesss():
    """S2: every sample's TCP by Pinocchio's FK (not the harness's pass) on the path within 1 nm, every joint step
    within v·dt, q0 its first configuration, and its value the harness's min clearance over samples 1 … N."""
    problem = load_problem("paper-s2")
    found = certified_bound(problem, starts=2)
    robot = problem.robot
    assert np.array_equal(found.q[0], problem.q0)
    for k, q in enumerate(found.q):
        assert np.linalg.norm(robot.task_point(q)[:2] - problem.samples.points[k][:2]) <= EXACT_TRACKING_M
    steps = np.abs(np.diff(found.q, axis=0))
    assert np.all(steps <= found.velocity_limits * np.diff(problem.samples.times)[:, None] + 1e-15)
    n = len(found.q)
    series = harness_series(problem, Trajectory(problem.samples, found.q, np.zeros(n)), np.zeros(n))
    assert found.value == series.clearance[1:].min()


def test_the_certificate_refuses_a_trajectory_beyond_a_limit():
    """The least-motion start on S1 is certified at the robot's limits; at a hundredth of the velocity limits its steps
    are too fast, and with a joint pushed past its limit at one sample it is refused too."""
    problem = load_problem("paper-s1")
    v_max, _ = velocity_limits(problem)
    task = _Task(problem)
    q = _tracked_start(problem, task, None, v_max)
    assert certify(problem, q, v_max, task) is not None
    assert certify(problem, q, 0.01 * v_max, task) is None
    beyond = q.copy()
    beyond[5, 0] = problem.robot.q_upper[0] + 0.5
    assert certify(problem, beyond, v_max, task) is None


def test_on_an_xyz_task_the_optimiser_raises_the_least_motion_starts_clearance(tmp_path):
    """panda-spheres in 6 parts (four free dimensions, no 1-D manifold): the certified value is at least the
    least-motion start's own min clearance after q0 (computed here by the harness on that start), and strictly above
    it (the optimiser moves the arm away from the spheres)."""
    text = (ROOT / "robots" / "scenes" / "panda-spheres.toml").read_text().replace("parts = 100", "parts = 6")
    scene = tmp_path / "short.toml"
    scene.write_text(text.replace('name = "panda-spheres"', 'name = "short"'))
    problem = load_problem(scene)
    v_max, _ = velocity_limits(problem)
    start = _tracked_start(problem, _Task(problem), None, v_max)
    n = len(start)
    series = harness_series(problem, Trajectory(problem.samples, start, np.zeros(n)), np.zeros(n))
    found = certified_bound(problem, starts=1)
    assert np.isfinite(found.value)
    assert found.value > series.clearance[1:].min() + 1e-3
    assert found.max_tracking_error_m <= EXACT_TRACKING_M and found.speed_limit_ratio <= 1.0


def test_the_command_lines_default_starts_are_the_modules():
    """``redbench best --starts`` defaults to the module's STARTS (the command line names it without importing the
    solvers)."""
    from redbench import cli
    from redbench.analysis.certified_bound import STARTS

    assert cli.CERTIFIED_STARTS == STARTS


def test_a_familys_shortfall_table_counts_by_hand():
    """Three instances with a certified bound of 50, 60 and 70 mm and two methods: ``a`` 10 mm short on each
    (comparable), ``b`` 5 mm above the bound on one (comparable: counted above it) and off the path on another
    (not comparable). Medians, counts and the above-the-bound count as computed by hand."""
    from types import SimpleNamespace

    import pandas as pd

    from redbench.reporting.certified_gaps import family_certified_blocks

    bounds = {"fam#0": 0.050, "fam#1": 0.060, "fam#2": 0.070}
    optima = [{"scene": s, "objective": "certified_min_clearance_after_q0", "value": v, "grid": 8,
               "clearance": np.zeros(11)} for s, v in bounds.items()]
    view = SimpleNamespace(store=SimpleNamespace(optima=lambda: optima))
    rows = []
    for s, v in bounds.items():
        rows.append({"scene": s, "label": "a", "status": "ok", "steps": 10, "min_clearance_after_q0_m": v - 0.010,
                     "max_tracking_error_m": 0.0, "max_orientation_error_rad": float("nan"), "speed_limit_ratio": 0.5})
    rows.append({"scene": "fam#0", "label": "b", "status": "ok", "steps": 10, "min_clearance_after_q0_m": 0.055,
                 "max_tracking_error_m": 0.0, "max_orientation_error_rad": float("nan"), "speed_limit_ratio": 0.5})
    rows.append({"scene": "fam#1", "label": "b", "status": "ok", "steps": 10, "min_clearance_after_q0_m": 0.040,
                 "max_tracking_error_m": 1e-3, "max_orientation_error_rad": float("nan"), "speed_limit_ratio": 0.5})
    table = family_certified_blocks("fam", view, pd.DataFrame(rows))[0]
    a, b = table.rows
    assert a[:3] == ["a", "3", "3"] and a[3].startswith("10 [") and a[4].startswith("10 [") and a[5] == "0"
    assert b[:3] == ["b", "2", "1"] and b[3].startswith("-5 ") and b[5] == "1"
    assert b[4].startswith("7.5 ")  # the median of −5 and 20 mm over all
