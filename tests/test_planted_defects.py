"""Checks that guard the suite's honesty, each tested by planting the failure it guards against: a cell key
that ignores a changed default, a floor that departs from its method, claim 6 reading another method's
counters, compare's direction for every metric, the orientation error by hand, and claims that need a series
that is not stored."""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
import sqlite3

import numpy as np
import pinocchio as pin
import pytest

from redbench.problem.catalog import load_problem
from redbench.reporting.claims import MISSING
from redbench.reporting.compare import compare
from redbench.running.cell import harness_series
from redbench.running.matrix import load_matrix
from redbench.running.metrics import METRIC_COLUMNS, TIMING_COLUMNS
from redbench.running.simulate import Trajectory
from tests.synthetic import claims_of, make_series, write_perf, write_store

RAMP = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])


def test_a_changed_default_gives_new_keys(tmp_path, monkeypatch):
    """A key hashes the method's resolved parameters, so a default changed in code (the code version unchanged
    here: the source on disk is the same) never reuses a cell computed with the old one. Planted defect: a key
    from the matrix's own parameters (empty here) would stay the same."""
    from redbench.methods.gpm import ClassicGPM

    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "m"\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n')
    before = load_matrix(matrix).cells[0]
    params = tuple(dataclasses.replace(p, default=0.5) if p.name == "feedback" else p for p in ClassicGPM.params)
    monkeypatch.setattr(ClassicGPM, "params", params)
    after = load_matrix(matrix).cells[0]
    assert (before.params, after.params) == ({}, {})  # the matrix sets nothing
    assert (before.resolved_params["feedback"], after.resolved_params["feedback"]) == (0.0, 0.5)
    assert after.key != before.key


def test_perf_refuses_a_floor_that_departs_from_its_method(monkeypatch):
    """A floor whose trajectory leaves its method's by 1e-6 rad at one step is not timed, and perf says so in
    one line. Planted defect: a same-work tolerance no floor exceeds would time it."""
    from redbench.perf import timing

    real = timing.floor_for

    class Departing:
        def __init__(self, floor):
            self.floor, self.k = floor, 0

        def reset(self, inputs):
            self.k = 0
            return self.floor.reset(inputs)

        def step(self, target, dt):
            self.k += 1
            q = np.array(self.floor.step(target, dt), float)
            return q + (1e-6 if self.k == 5 else 0.0)

    monkeypatch.setattr(timing, "floor_for", lambda method: None if real(method) is None else Departing(real(method)))
    figures = timing.measure_scene("paper-s1", methods=("gpm",), rounds=1)
    assert figures.floor_notes["gpm"] == "floor differs from the method by 1e-06 (not timed)"
    assert "gpm" not in figures.floors and "gpm" in figures.methods
    line = next(line for line in timing.describe(figures).splitlines() if line.strip().startswith("gpm "))
    assert line.endswith("floor differs from the method by 1e-06 (not timed)")


TIMING = [("paper-timing", m, {}, make_series(RAMP), "ok") for m in ("stepwise", "gpm-adaptive", "gpm-improved")]
RESOLVED = {("paper-timing", "gpm-improved"): {"tolerance": 1e-6}}


def test_claim_6_reads_the_improved_gpms_own_corrections(tmp_path):
    """Planted defect: claim 6 reading the corrections of another method. Here only the other two methods report
    corrections, so claim 6 must say the improved GPM made none and leave the claim not measured; with the counts
    the other way round it counts the improved GPM's 12."""
    others = {("paper-timing", "stepwise"): {"corrections": 7}, ("paper-timing", "gpm-adaptive"): {"corrections": 7},
              ("paper-timing", "gpm-improved"): {"corrections": 0}}
    claim = claims_of(write_store(tmp_path / "a", TIMING, diagnostics=others, resolved=RESOLVED))["6"]
    assert claim.verdict == MISSING and "0 corrections in 10 samples" in claim.measured
    assert "the improved GPM made no correction" in claim.measured and "7 corrections" not in claim.measured
    own = {("paper-timing", "stepwise"): {"corrections": 0}, ("paper-timing", "gpm-improved"): {"corrections": 12}}
    folder = write_store(tmp_path / "b", TIMING, diagnostics=own, resolved=RESOLVED)
    write_perf(folder, {"stepwise": (20.0, 18.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)},
               rounds=10)
    claim = claims_of(folder)["6"]
    assert claim.verdict != MISSING and "12 corrections in 10 samples" in claim.measured


# Every compared metric and which way is better, written from what each metric means (not from compare.py)
BETTER = {
    "max_tracking_error_m": "lower", "rms_tracking_error_m": "lower", "max_orientation_error_rad": "lower",
    "min_clearance_m": "higher", "initial_clearance_m": "higher", "min_dmin_m": "higher", "collisions": "lower",
    "velocity_fluctuation": "lower", "rms_joint_acceleration": "lower", "max_joint_speed": "lower",
    "max_joint_step": "lower", "velocity_variation": "lower", "joint_travel_per_m": "lower",
    **{f"{m}_prismatic": "lower" for m in ("velocity_fluctuation", "rms_joint_acceleration", "max_joint_speed",
                                          "max_joint_step", "velocity_variation", "joint_travel_per_m")},
    "final_H": "lower", "max_H": "lower", "sum_H": "lower", "median_step_s": "lower", "p90_step_s": "lower",
    "total_s": "lower",
    "speed_limit_ratio": "lower", "acceleration_limit_ratio": "lower", "jerk_limit_ratio": "lower",
    "executable_as_timed": "higher", "time_optimal_duration_s": "lower", "duration_ratio": "lower",
    "longest_stall_samples": "lower", "stalled": "lower", "on_path": "higher",
    "min_clearance_after_q0_m": "higher", "sum_H_after_q0": "lower", "acceleration_limit_ratio_in_motion": "lower",
    "jerk_limit_ratio_in_motion": "lower", "executable_in_motion": "higher",
}
# records of how a figure was computed, not results: never judged better or worse
RECORDS = ("steps", "timed_runs", "time_optimal_gridpoints")


def _set_metrics(directory, metrics: dict) -> None:
    with sqlite3.connect(directory / "results.sqlite") as conn:
        conn.execute("UPDATE cells SET metrics = ?", (json.dumps(metrics),))
    conn.close()


@pytest.mark.parametrize("timing", [False, True])
def test_compare_knows_the_direction_of_every_metric(tmp_path, timing):
    """One cell, every metric 1.0 in A; in B every metric 50 % worse (up for lower-is-better, down for higher),
    then 50 % better. Every compared metric must be flagged when worse and none when better. Planted defect:
    one lower-is-better metric counted as higher-is-better (velocity fluctuation) fails both."""
    compared = {m for m in METRIC_COLUMNS if m not in RECORDS and (timing or m not in TIMING_COLUMNS)}
    assert compared <= set(BETTER), sorted(compared - set(BETTER))  # a new metric needs its direction here
    a = write_store(tmp_path / "a", [("paper-s1", "gpm", {}, make_series(RAMP), "ok")])
    _set_metrics(a, {m: 1.0 for m in METRIC_COLUMNS})
    for name, factor in (("worse", 1.5), ("better", 0.5)):
        b = tmp_path / name
        shutil.copytree(a, b)
        _set_metrics(b, {m: (factor if BETTER.get(m) == "lower" else 2 - factor) for m in METRIC_COLUMNS})
        flagged = set(compare(a, b, threshold=0.05, timing=timing).regressions.metric)
        assert flagged == (compared if name == "worse" else set()), name


def test_orientation_error_by_hand_on_known_rotations(tmp_path):
    """The harness's ε_k = ‖log3(R_d,kᵀ R_k)‖ on a pose task. (1) The path holds q0's orientation and the hand
    turns by α_k about joint 7's axis (only q7 moves): ε_k = |α_k|, by hand. (2) The Panda held at q0 while
    panda-pose's path turns about world z by 0.4 rad along its line: ε_k is the angle of R_d,kᵀ R0, computed
    here from the trace (arccos((tr − 1)/2)), not from log3. Planted defect: ε forced to 0 fails both."""
    text = (load_problem("panda-pose").scene.path.read_text()
            .replace("turn = 0.4", "turn = 0.0").replace("turn = 0.25", "turn = 0.0"))
    flat = tmp_path / "flat.toml"
    flat.write_text(text)
    problem = load_problem(flat)
    samples = problem.samples
    n = len(samples.times)
    alpha = np.linspace(0.0, 0.9, n)
    q = np.tile(problem.q0, (n, 1))
    q[:, 6] += alpha
    series = harness_series(problem, Trajectory(samples, q, np.zeros(n)), np.zeros(n))
    np.testing.assert_allclose(series.orientation_error, alpha, atol=1e-12)

    problem = load_problem("panda-pose")
    samples = problem.samples
    n = len(samples.times)
    held = np.tile(problem.q0, (n, 1))
    series = harness_series(problem, Trajectory(samples, held, np.zeros(n)), np.zeros(n))
    r0 = pin.SE3(problem.robot.frame_placement(problem.q0)).rotation
    by_trace = [math.acos(min(1.0, max(-1.0, (np.trace(r.T @ r0) - 1) / 2))) for r in samples.rotations]
    np.testing.assert_allclose(series.orientation_error, by_trace, atol=1e-7)  # acos loses digits near 0
    assert series.orientation_error.max() > 0.4  # the line's 0.4 rad, then the arc's tilt on top
    assert series.orientation_error[0] == pytest.approx(0.0, abs=1e-12)


def test_claims_without_a_stored_series_are_not_measured_naming_the_cells(tmp_path):
    """Every cell a claim reads is ok but none has a stored series (a matrix's ``series = N`` past N): the claims
    that need a series say "not measured" and name the cells; none raises. (Claim 5 raised AttributeError.)"""
    gpm = [("paper-gpm", "gpm-adaptive", {"period": p, "psi": -1.0}, make_series(RAMP), "ok")
           for p in (0.01, 0.005, 0.001)]
    sweeps = [(s, "stepwise", {"k": k}, make_series(RAMP), "ok") for s in ("paper-s1", "paper-s2")
              for k in (0.001, 0.006)]
    sweeps += [(s, "gpm", {"k": k}, make_series(RAMP), "ok") for s in ("window", "paper-s1")
               for k in (-1e-4, -1e-3)]
    plain = [(s, "stepwise", {}, make_series(RAMP), "ok") for s in ("paper-s1", "paper-s2", "paper-s2-lambda40",
                                                                       "window")]
    found = claims_of(write_store(tmp_path / "s", gpm + sweeps + plain + TIMING, keep_series=False,
                                  resolved=RESOLVED))
    assert found["3"].verdict == MISSING and found["3"].measured == "no stored series for paper-s1/stepwise#0"
    assert found["5"].verdict == MISSING
    assert found["5"].measured.startswith("no stored series for paper-gpm/gpm-adaptive")
    assert found["5"].measured.count("paper-gpm/") == 3
    assert found["7a"].verdict == MISSING and "paper-s2/stepwise" in found["7a"].measured
    for number in ("1", "2", "4", "7b"):  # metrics only: measured as usual
        assert found[number].verdict != MISSING, number


def test_the_spatial_check_without_a_stored_series_is_not_measured(tmp_path):
    from redbench.reporting.results_view import ResultsView
    from redbench.reporting.spatial_checks import check_scene

    pose = dataclasses.replace(make_series(RAMP), orientation_error=np.zeros(11))
    store = write_store(tmp_path / "s", [("panda-pose", "stepwise", {}, pose, "ok"),
                                         ("panda-pose", "stepwise", {"manifold": "numeric"}, pose, "ok")],
                        keep_series=False)
    view = ResultsView(store)
    try:
        check = check_scene(view, "panda-pose")
    finally:
        view.close()
    assert check.verdict == MISSING
    assert check.tracking == 'no stored series for panda-pose/stepwise#0, panda-pose/stepwise {"manifold":"numeric"}#0'


def test_a_claim_without_its_cells_names_the_cells_it_wants(tmp_path):
    found = claims_of(write_store(tmp_path / "s", [("paper-s1", "gpm", {}, make_series(RAMP), "ok")]))
    assert found["1"].verdict == MISSING
    assert found["1"].measured.startswith("no ok cell paper-s1/stepwise, paper-s2/stepwise, "
                                          "paper-s2-lambda40/stepwise, window/stepwise")
    assert found["6"].measured == ("no ok cell paper-timing/stepwise, paper-timing/gpm-adaptive, "
                                   "paper-timing/gpm-improved")


def test_a_methods_own_counters_reach_the_report_and_the_explorer(tmp_path):
    """Method.diagnostics are stored, then shown (the README promised it; they were in neither)."""
    from redbench.reporting.explorer.payload import ID_COLUMNS, cells_payload
    from redbench.reporting.report import build_report
    from redbench.reporting.results_view import ResultsView

    cells = [("paper-s1", "gpm-improved", {}, make_series(RAMP), "ok"),
             ("paper-s2", "gpm-improved", {}, make_series(RAMP), "ok")]
    store = write_store(tmp_path / "s", cells, diagnostics={("paper-s1", "gpm-improved"): {"corrections": 3},
                                                            ("paper-s2", "gpm-improved"): {"corrections": 9}})
    text = build_report(store)[0].read_text()
    assert "| gpm-improved | corrections | 2 | 6 | 3 | 9 |" in text
    view = ResultsView(store)
    try:
        payload, _ = cells_payload(view)
    finally:
        view.close()
    column = ID_COLUMNS.index("diagnostics")
    assert sorted(row[column] for row in payload["rows"]) == ['{"corrections": 3}', '{"corrections": 9}']


CORRECTED = {("paper-timing", "gpm-improved"): {"corrections": 10}}


@pytest.mark.parametrize("cpu, verdict, says", [
    # stepwise 20 / GPM 30 = 0.67, / improved 50 = 0.40; every method at 20/18 = 1.11 of its floor
    ({"stepwise": (20.0, 18.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)}, "holds",
     "stepwise/GPM 0.67, stepwise/improved 0.40"),
    # the same stepwise step, but 2.0× its floor: the ratio would measure code
    ({"stepwise": (20.0, 10.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)}, "not measured",
     "not judged: stepwise above 1.3× its floor"),
    # 29 / 30 = 0.967: within the 5 % tie margin, so stepwise is not faster
    ({"stepwise": (29.0, 26.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)}, "does not hold",
     "stepwise/GPM 0.97"),
])
def test_claim_6_is_judged_on_interleaved_medians_of_methods_near_their_floors(tmp_path, cpu, verdict, says):
    """Claim 6 reads redbench perf's CPU-time medians; a method far above its lean floor leaves it unjudged; a
    ratio within the tie margin does not make stepwise faster. Figures computed by hand in the comments; with
    3 rounds no 95 % interval exists and the claim is not judged."""
    folder = write_store(tmp_path / "s", TIMING, diagnostics=CORRECTED, resolved=RESOLVED)
    write_perf(folder, cpu, rounds=10)  # every round the same: the interval is the point
    claim = claims_of(folder)["6"]
    assert claim.verdict == verdict and says in claim.measured, claim.measured
    assert "the floors' own ratios" in claim.measured
    write_perf(folder, cpu, rounds=3)
    claim = claims_of(folder)["6"]
    assert verdict == "not measured" or "too few interleaved rounds" in claim.measured


def test_claim_6_is_undecided_when_the_round_ratios_reach_the_tie_band(tmp_path):
    """Ten interleaved rounds of stepwise against GPM at 30 µs: stepwise 24 µs in six rounds and 29.4 µs in four
    (ratios 0.80 and 0.98). The median ratio is 0.80, but the 95 % order-statistic interval over 10 rounds runs
    from the 2nd to the 9th smallest, up to 0.98, inside the 5 % tie band: undecided, not "holds"."""
    folder = write_store(tmp_path / "s", TIMING, diagnostics=CORRECTED, resolved=RESOLVED)
    cpu = {"stepwise": (24.0, 22.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)}
    write_perf(folder, cpu, rounds=10, per_round={"stepwise": [24.0] * 6 + [29.4] * 4})
    claim = claims_of(folder)["6"]
    assert claim.verdict == "undecided", claim.measured
    assert "stepwise/gpm-adaptive 0.80 [0.80, 0.98]" in claim.measured, claim.measured


def test_claim_6_refuses_perf_figures_of_other_code_or_none(tmp_path):
    folder = write_store(tmp_path / "s", TIMING, diagnostics=CORRECTED, resolved=RESOLVED)
    claim = claims_of(folder)["6"]
    assert claim.verdict == "not measured" and "no perf.json beside the results" in claim.measured
    write_perf(folder, {"stepwise": (20.0, 18.0), "gpm-adaptive": (30.0, 27.0), "gpm-improved": (50.0, 45.0)},
               code_version="older")
    claim = claims_of(folder)["6"]
    assert claim.verdict == "not measured"
    assert "perf.json timed code older, the latest run is code test" in claim.measured
