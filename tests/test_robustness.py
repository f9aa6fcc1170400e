"""The perturbation probe (redbench.running.robustness): knife-edge cells found, robust ones not."""

import numpy as np
import pytest

import redbench
from redbench.running.robustness import DIVERGED_DQ, PERTURBATION, diverged, perturbation, probe_record


def test_the_perturbation_is_declared_size_fixed_and_within_limits():
    q0 = np.array([0.0, 1.0, -1.0])
    (qa, sa), (qb, sb) = perturbation(q0, q0 - 1, q0 + 1), perturbation(q0, q0 - 1, q0 + 1)
    assert np.array_equal(qa, qb) and np.array_equal(sa, sb)  # the same probe for every run of a cell
    assert np.max(np.abs(qa - q0)) == pytest.approx(PERTURBATION) and np.max(np.abs(sa)) == pytest.approx(PERTURBATION)
    q, _ = perturbation(q0, q0, q0 + 1)  # at a lower limit: clipped, never outside
    assert np.all(q >= q0)


def test_a_perturbed_problem_moves_q0_the_path_and_every_obstacle_by_the_perturbation():
    problem = redbench.load_problem("paper-s1")
    q0, shift = perturbation(problem.q0, problem.robot.q_lower, problem.robot.q_upper)
    moved = problem.perturbed(q0, shift)
    start = problem.robot.frame_placement(q0).translation  # FK of the new q0 by the robot, not by the probe
    np.testing.assert_array_equal(moved.samples.points[0], start)
    assert np.max(np.abs(moved.samples.points - problem.samples.points)) < 1e-8
    before = {g.name: g.placement.translation for g in problem.geometry_model.geometryObjects}
    for g in moved.geometry_model.geometryObjects:
        expected = before[g.name] + (shift if g.name.startswith("obstacle:") else 0.0)
        np.testing.assert_allclose(g.placement.translation, expected, rtol=0, atol=1e-15)
    # the scene's own problem is untouched
    assert problem.geometry_model is not moved.geometry_model and np.array_equal(problem.q0, problem.scene.q0)


def test_a_flipped_outcome_is_knife_edge_and_a_moved_trajectory_is_only_diverged():
    q = np.zeros((3, 2))
    clear = {"collisions": 0.0, "executable_as_timed": 1.0}
    record = probe_record("ok", clear, q, "ok", {**clear, "collisions": 2.0}, q + 1e-9)
    assert record["knife_edge"] and record["flips"] == ["collisions"] and not diverged(record)
    record = probe_record("ok", clear, q, "ok", clear, q + 10 * DIVERGED_DQ)
    assert not record["knife_edge"] and diverged(record)
    record = probe_record("ok", clear, q, "failed", None, None)
    assert record["knife_edge"] and record["flips"] == ["status", "collisions", "executable_as_timed"]
    assert probe_record("failed", None, None, "failed", None, None)["knife_edge"] is False
    assert probe_record("ok", clear, q, "timeout", None, None)["knife_edge"] is None  # undecided, not a flip


def test_every_stored_cell_carries_its_probe(tmp_path):
    from redbench.running.export import cells_frame
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix

    run_matrix(load_matrix("paper", only="paper-s1/stepwise*"), tmp_path, progress=False, executor="inline")
    frame = cells_frame(tmp_path)
    assert len(frame) >= 1 and frame.knife_edge.notna().all()
    # a smooth, exactly tracking method: the probe's trajectory stays within a small multiple of the perturbation
    assert (frame.probe_max_dq < 100 * PERTURBATION).all() and not frame.knife_edge.any()


def test_robust_means_neither_knife_edge_nor_diverged():
    from redbench.running.robustness import robust

    assert robust(False, 1e-9) and robust("False", float("nan")) and robust(None, None)
    assert not robust(True, 1e-9) and not robust("True", 1e-9)
    assert not robust(False, 10 * DIVERGED_DQ) and robust(False, 0.5 * DIVERGED_DQ)


def test_the_committed_comparison_skips_cells_that_are_not_robust_and_catches_a_robust_change():
    """A fresh export against a committed one: a knife-edge or diverged cell may differ in anything but its
    identity; a robust cell's collision count or clearance may not."""
    import pandas as pd

    from tests.committed import assert_same_non_timing

    committed = pd.DataFrame({"scene": ["a", "b", "c"], "method": ["m"] * 3, "params": ["{}"] * 3, "repeat": [0] * 3,
                              "status": ["ok"] * 3, "message": [""] * 3, "collisions": [0.0, 0.0, 0.0],
                              "min_clearance_m": [0.01, 0.02, 0.03], "knife_edge": [True, False, False],
                              "knife_edge_flips": ["collisions", "", ""], "probe_max_dq": [1e-9, 0.5, 1e-9]})
    fresh = committed.assign(collisions=[4.0, 7.0, 0.0], min_clearance_m=[-0.01, -0.02, 0.03])
    assert_same_non_timing(fresh, committed)  # a (knife-edge) and b (diverged) may change
    with pytest.raises(AssertionError, match="collisions"):
        assert_same_non_timing(fresh.assign(collisions=[4.0, 7.0, 1.0]), committed)
    with pytest.raises(AssertionError, match="min_clearance_m"):
        assert_same_non_timing(fresh.assign(min_clearance_m=[-0.01, -0.02, 0.0301]), committed)
