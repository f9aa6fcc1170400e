"""The family statistics against hand computations, another library and brute force: McNemar's exact test,
the exact conditional interval (statsmodels' Clopper–Pearson; its agreement with the test, brute force), the power
(enumeration with scipy's binomial test, Connor's normal approximation), Holm, margins, order-statistic
intervals, per-instance outcomes with repeats and failures, strata and claim rates."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from redbench.reporting.family_stats import (
    EXACT_TRACKING_M,
    claim_rates,
    conditional_difference,
    detectable_difference,
    holm,
    instance_outcomes,
    mcnemar_exact,
    mcnemar_power,
    median_interval,
    paired_binary,
    paired_metric,
    sign_test,
    strata,
    win_tie_loss,
)


def test_mcnemar_exact_by_hand_and_against_statsmodels():
    from statsmodels.stats.contingency_tables import mcnemar
    # 5 against 1 discordant pairs: 2 P(X ≤ 1), X ~ B(6, 1/2) = 2 · 7/64
    assert mcnemar_exact(5, 1) == pytest.approx(2 * 7 / 64)
    assert mcnemar_exact(0, 0) == 1.0
    for b, c in ((3, 9), (12, 4), (0, 7), (20, 20)):
        assert mcnemar_exact(b, c) == pytest.approx(mcnemar([[10, b], [c, 30]], exact=True).pvalue)


def test_the_conditional_interval_is_clopper_pearson_by_statsmodels_and_agrees_with_mcnemar():
    """(b − c)/n with ψ̂(2θ − 1) over statsmodels' Clopper–Pearson ("beta") interval of θ = b/(b + c); and by brute
    force over every (b, c) with b + c ≤ 40 at n = 60: the interval excludes 0 exactly when McNemar's exact p is
    below 0.05 (the issue's "[−3.6, −0.0] with p 0.065" cannot happen)."""
    from statsmodels.stats.proportion import proportion_confint
    b, c, n = 14, 5, 80
    low_theta, high_theta = proportion_confint(b, b + c, alpha=0.05, method="beta")
    share = (b + c) / n
    assert conditional_difference(b, c, n) == pytest.approx(((b - c) / n, share * (2 * low_theta - 1),
                                                             share * (2 * high_theta - 1)), abs=1e-12)
    assert conditional_difference(0, 0, 10) == (0.0, 0.0, 0.0)
    for discordant in range(1, 41):
        for first in range(discordant + 1):
            difference, low, high = conditional_difference(first, discordant - first, 60)
            assert low <= difference <= high
            assert (low > 0 or high < 0) == (mcnemar_exact(first, discordant - first) < 0.05), (first, discordant)


def test_power_equals_enumeration_with_scipys_binomial_test():
    """The vectorised power against the sum over every (discordant count, first's count) of scipy's
    ``binomtest`` decisions (n = 30)."""
    n, psi, delta = 30, 0.4, 0.25
    share = (psi + delta) / (2 * psi)
    brute = 0.0
    for discordant in range(n + 1):
        for b in range(discordant + 1):
            if discordant and stats.binomtest(b, discordant, 0.5).pvalue <= 0.05:
                brute += stats.binom.pmf(discordant, n, psi) * stats.binom.pmf(b, discordant, share)
    assert mcnemar_power(n, psi, delta) == pytest.approx(brute, abs=1e-12)


def test_detectable_difference_reaches_the_power_and_matches_connor_for_large_n():
    n, psi = 1000, 0.2
    delta = detectable_difference(n, psi)
    assert mcnemar_power(n, psi, delta) >= 0.8 > mcnemar_power(n, psi, 0.97 * delta)
    # Connor (1987): n = (z_{α/2} √ψ + z_β √(ψ − δ²))² / δ², solved for δ
    z_a, z_b = stats.norm.ppf(0.975), stats.norm.ppf(0.8)
    connor = next(d for d in np.linspace(1e-3, psi, 20000)
                  if (z_a * math.sqrt(psi) + z_b * math.sqrt(psi - d * d)) ** 2 / d ** 2 <= n)
    assert delta == pytest.approx(connor, rel=0.05)
    # too few discordant pairs: even all of them one way is not significant at n = 40, ψ = 5 % (2 pairs)
    assert math.isnan(detectable_difference(40, 0.05))


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 -> monotone 0.02, 0.03, 0.06, 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])  # 0.5 · 2 = 1, then max(1, 0.9 · 1)
    assert holm([]) == []


def test_win_tie_loss_at_margins_by_hand():
    d = np.array([0.0, 5e-5, -5e-5, 2e-4, -2e-4, 3e-3, -np.inf, np.nan])
    assert str(win_tie_loss(d, 0.0)) == "3 / 2 / 3"  # 0 and NaN (two failed runs) tie
    assert str(win_tie_loss(d, 1e-4)) == "2 / 4 / 2"
    assert str(win_tie_loss(d, 1e-3)) == "1 / 6 / 1"  # −∞ (only the first failed) is a loss at every margin
    assert str(win_tie_loss(d, 1e-3, higher_is_better=False)) == "1 / 6 / 1"
    assert str(win_tie_loss(-d[:6], 1e-4)) == "1 / 3 / 2"  # the signs turned: −2e-4 and −3e-3 lose
    assert sign_test(9, 1) == pytest.approx(2 * 11 / 1024) and sign_test(0, 0) == 1.0


def test_median_interval_is_the_order_statistics_interval_by_hand():
    """n = 10: P(2 ≤ X ≤ 8), X ~ B(10, 1/2), is 1 − 2 · 11/1024 = 0.979 ≥ 0.95 while ranks 3..8 give 0.891, so
    the 95 % interval is (x₍₂₎, x₍₉₎); ±∞ count as ranks."""
    x = np.array([7.0, 3, 9, 1, 10, 2, 8, 4, 6, 5])
    assert median_interval(x) == (5.5, 2.0, 9.0)
    with_failures = np.array([-np.inf, -np.inf, 1.0, 2, 3, 4, 5, 6, 7, 8])
    median, low, high = median_interval(with_failures)
    assert (median, low, high) == (3.5, -np.inf, 7.0)
    assert median_interval(x) == median_interval(x[::-1])  # no resampling: the same digits every time


def _cells(rows):
    base = {"status": "ok", "collisions": 0, "max_tracking_error_m": 1e-4, "max_H": 1.0, "initial_clearance_m": 0.05}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_instance_outcomes_over_repeats_and_failures():
    cells = _cells([
        {"scene": "f#0", "label": "a", "repeat": 0, "min_clearance_m": 0.010},
        {"scene": "f#0", "label": "a", "repeat": 1, "min_clearance_m": 0.012},
        {"scene": "f#0", "label": "b", "repeat": 0, "min_clearance_m": 0.020},
        {"scene": "f#0", "label": "b", "repeat": 1, "status": "failed", "min_clearance_m": None},
        {"scene": "f#1", "label": "a", "repeat": 0, "min_clearance_m": 0.05, "max_H": 0.0},
        {"scene": "f#1", "label": "a", "repeat": 1, "min_clearance_m": 0.05, "max_H": 0.0},
        {"scene": "f#1", "label": "b", "repeat": 0, "min_clearance_m": -0.003, "collisions": 2},
        {"scene": "f#1", "label": "b", "repeat": 1, "min_clearance_m": -0.003, "collisions": 2},
    ])
    out = instance_outcomes(cells).set_index(["scene", "label"])
    assert len(out) == 4 and set(out.repeats) == {2}
    assert out.loc[("f#0", "a")].clearance == pytest.approx(0.011) and out.loc[("f#0", "a")].clear
    failed = out.loc[("f#0", "b")]
    assert not failed.ok and not failed.clear and failed.clearance == -np.inf and failed.max_error == np.inf
    assert failed.engaged  # a failed run stays in the engaged stratum
    assert not out.loc[("f#1", "a")].engaged and out.loc[("f#1", "a")].at_q0
    assert not out.loc[("f#1", "b")].clear
    exact, clear, clear_engaged = (c.rate for c in claim_rates(cells, label="a"))
    assert (exact.k, exact.n) == (0, 2)  # 1e-4 m
    assert (clear.k, clear.n) == (2, 2)  # two instances, not four rows: k ≤ n with repeats
    assert (clear_engaged.k, clear_engaged.n) == (1, 1)  # only f#0 engaged a's criterion


def test_strata_by_hand():
    cells = _cells([
        # f#0: both closest approaches at q0 (0.05 = the initial clearance)
        {"scene": "f#0", "label": "a", "min_clearance_m": 0.05},
        {"scene": "f#0", "label": "b", "min_clearance_m": 0.05},
        # f#1: nobody clear
        {"scene": "f#1", "label": "a", "min_clearance_m": -0.01, "collisions": 1},
        {"scene": "f#1", "label": "b", "status": "failed", "min_clearance_m": None},
        # f#2: informative
        {"scene": "f#2", "label": "a", "min_clearance_m": 0.02},
        {"scene": "f#2", "label": "b", "min_clearance_m": 0.04},
    ])
    s = strata(instance_outcomes(cells))
    assert list(s.q0_bound) == [True, False, False]
    assert list(s.none_clear) == [False, True, False]
    assert list(s.informative) == [False, False, True]


def test_paired_comparisons_on_a_known_table():
    rows = []
    for i in range(10):
        rows.append({"scene": f"f#{i}", "label": "stepwise", "min_clearance_m": 0.010 + 0.001 * i,
                     "max_tracking_error_m": 0.0 if i < 9 else 1e-6, "collisions": 0 if i else 3})
        rows.append({"scene": f"f#{i}", "label": "gpm", "status": "ok" if i < 9 else "failed",
                     "min_clearance_m": 0.012})
    out = instance_outcomes(_cells(rows))
    clearance = paired_metric(out, "stepwise", "gpm", "clearance", margin=1e-3, sensitivity=(0.0, 1e-3))
    # where both finished (f#9 left out: gpm failed, counted once in the primary): differences (mm)
    # −2, −1, 0, 1, 2, 3, 4, 5, 6 -> 6 wins, 1 tie, 2 losses at 1 mm
    assert clearance.pairs == 9 and clearance.left_out == 1
    assert str(clearance.counts) == "6 / 1 / 2" and str(clearance.sensitivity[0.0]) == "6 / 1 / 2"
    assert clearance.p == pytest.approx(sign_test(6, 2))
    assert clearance.effect == pytest.approx(4 / 9)
    binary = paired_binary(out, "stepwise", "gpm")
    # stepwise clear on 1..9 (i = 0 has contacts); gpm clear on 0..8 (9 failed)
    assert (binary.both, binary.a_only, binary.b_only, binary.neither) == (8, 1, 1, 0)
    assert (binary.a_failed, binary.a_collided, binary.b_failed, binary.b_collided) == (0, 1, 1, 0)
    assert binary.difference == 0.0 and binary.p == 1.0
    claims = claim_rates(_cells(rows))
    assert EXACT_TRACKING_M == 1e-9
    assert (claims[0].rate.k, claims[0].rate.n) == (9, 10)  # 1e-6 m on f#9 is tracking, not exact
    assert (claims[1].rate.k, claims[1].rate.n) == (9, 10)  # f#0 in contact


def test_a_failure_is_counted_once_on_a_synthetic_family_with_failures():
    """30 instances; b fails on 10 of them (where a keeps 5 mm) and elsewhere both keep the same clearance. The
    primary outcome counts the 10 failures (a_only = 10, b's parts 10 failed / 0 collided); the clearance
    comparison leaves those 10 out, so it is a tie on every one of the 20 where both finished: no second count
    of the same failures as clearance losses."""
    rows = []
    for i in range(30):
        rows.append({"scene": f"f#{i}", "label": "a", "min_clearance_m": 0.005})
        rows.append({"scene": f"f#{i}", "label": "b", "min_clearance_m": 0.005 if i >= 10 else None,
                     "status": "ok" if i >= 10 else "failed"})
    out = instance_outcomes(_cells(rows))
    binary = paired_binary(out, "a", "b")
    assert (binary.a_only, binary.b_only, binary.b_failed, binary.b_collided) == (10, 0, 10, 0)
    clearance = paired_metric(out, "a", "b", "clearance", margin=1e-3)
    assert (clearance.pairs, clearance.left_out, str(clearance.counts)) == (20, 10, "0 / 20 / 0")
    assert clearance.p == 1.0 and (clearance.effect, clearance.low, clearance.high) == (0.0, 0.0, 0.0)


def test_an_effect_under_the_margin_has_an_interval_holding_zero():
    """Every difference inside the 1 mm margin (±0.9 mm, 400 instances, a systematic 0.4 mm in a's favour): the
    sign test sees no win or loss and the effect's interval is [0, 0], however many instances; the raw median
    would have excluded 0."""
    rng = np.random.default_rng(0)
    rows = []
    for i in range(400):
        shift = float(rng.uniform(-0.0005, 0.0009))
        rows.append({"scene": f"f#{i}", "label": "a", "min_clearance_m": 0.01 + shift})
        rows.append({"scene": f"f#{i}", "label": "b", "min_clearance_m": 0.01})
    clearance = paired_metric(instance_outcomes(_cells(rows)), "a", "b", "clearance", margin=1e-3)
    assert str(clearance.counts) == "0 / 400 / 0" and clearance.p == 1.0
    assert clearance.low <= 0.0 <= clearance.high
    assert median_interval(clearance.differences)[1] > 0  # what the raw median's interval said


def test_power_is_stated_at_holms_first_step_level_with_each_pairs_own_n():
    """Two families, 2 binary and 2 clearance tests: m = 4, so each detectable difference is at α/4, computed
    with the pair's own n (40 and 25 instances): larger than at α = 0.05, or none where α = 0.05 had one."""
    from redbench.reporting.family_report import compared_families
    rows = []
    for family, n in (("planar3r-near-path", 40), ("window-opening", 25)):
        for i in range(n):
            rows.append({"scene": f"{family}#{i}", "label": "stepwise", "min_clearance_m": 0.01})
            rows.append({"scene": f"{family}#{i}", "label": "gpm", "min_clearance_m": 0.01 if i % 3 else -0.01,
                         "collisions": 0 if i % 3 else 2})
    cells = _cells(rows)
    cells["method"], cells["params"] = cells.label, "{}"
    comparisons, adjusted, _ = compared_families(cells)
    assert len(adjusted) == 4
    for fc, n in zip(comparisons, (40, 25)):
        (b,) = fc.collision_free
        share = (b.a_only + b.b_only) / b.n
        assert b.n == n and b.alpha == pytest.approx(0.05 / 4)
        # the interval is simultaneous over the 4 tests: Clopper–Pearson at 1 − 0.05/4, by statsmodels
        from statsmodels.stats.proportion import proportion_confint
        low_theta, high_theta = proportion_confint(b.a_only, b.a_only + b.b_only, alpha=0.05 / 4, method="beta")
        assert (b.low, b.high) == pytest.approx((share * (2 * low_theta - 1), share * (2 * high_theta - 1)))
        assert (b.low > 0 or b.high < 0) <= (adjusted[id(b)] < 0.05)  # an interval clear of 0: Holm significant
        at_holm, at_alpha = detectable_difference(n, share, 0.05 / 4), detectable_difference(n, share, 0.05)
        assert math.isnan(b.detectable) == math.isnan(at_holm)
        if n == 40:
            assert b.detectable == pytest.approx(at_holm) and at_holm > at_alpha
        else:  # 9 of 25 discordant: a difference detectable at α = 0.05 has none at Holm's level
            assert math.isnan(at_holm) and not math.isnan(at_alpha)


def test_every_statistic_is_deterministic():
    rng = np.random.default_rng(3)
    rows = [{"scene": f"f#{i}", "label": label, "min_clearance_m": float(rng.normal(0.01, 0.005))}
            for i in range(200) for label in ("a", "b")]
    out = instance_outcomes(_cells(rows))
    first, second = paired_metric(out, "a", "b", "clearance", 1e-3), paired_metric(out, "a", "b", "clearance", 1e-3)
    assert (first.effect, first.low, first.high, first.p) == (second.effect, second.low, second.high, second.p)


def test_a_family_matrix_with_repeats_is_reported(tmp_path):
    """Two repeats of 4 instances: every rate counts instances (n = 4), the run's own margin is used."""
    from redbench.reporting.report import build_report
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix

    matrix = tmp_path / "m.toml"
    matrix.write_text('name = "rep"\ntiming_repeats = 0\nrepeats = 2\n[margins]\nmin_clearance_m = 0.0005\n'
                      '[[groups]]\nscenes = ["planar3r-near-path:4"]\nmethods = ["stepwise", "gpm"]\nseries = 0\n')
    run_matrix(load_matrix(matrix), tmp_path / "out", progress=False)
    (tmp_path / "out" / "appendix.md").write_text("stale")
    text = build_report(tmp_path / "out")[0].read_text()
    assert "over its 2 repeats" in text and "margin of 0.5 mm" in text
    # the report opens with the family's answers; its strata and figures are in the appendix, which links back
    assert text.index("What this run shows, per family") < text.index("**Run**")
    assert "| planar3r-near-path | 4 instances × 2 methods;" in text and "(appendix.md)" in text
    appendix = (tmp_path / "out" / "appendix.md").read_text()
    assert "Strata of planar3r-near-path's 4 instances" in appendix and "Strata of" not in text
    assert "(report.md)" in appendix and (tmp_path / "out" / "appendix.html").is_file()
    assert "| planar3r-near-path | 2 | share of all the instances where stepwise is collision free |" in text
    row = next(line for line in text.splitlines() if line.startswith("| planar3r-near-path | 2 | share of all"))
    k = int(row.split("(")[-1].split("/")[0])
    assert row.split("(")[-1].startswith(f"{k}/4)") and 0 <= k <= 4  # k of the 4 instances, not of the 8 rows


def test_the_committed_family_section_is_recomputed_from_the_committed_export(tmp_path):
    """Every table and paragraph of results/families/report.md's family section but the draw counts (which
    come from the family files) is recomputed, to the printed digit, from results/families/cells.csv alone:
    the export is at full precision (float64 round trip) and the statistics use no resampling."""
    from redbench.reporting.document import Document, Paragraph, Table
    from redbench.reporting.family_report import family_section
    from tests.committed import committed_csv, committed_text

    cells = committed_csv("results/families/cells.csv", dtype={"message": str, "params": str})
    cells["label"] = cells.method + np.where(cells.params == "{}", "", " " + cells.params)
    section = family_section(cells, tmp_path, None)
    blocks = [b for b in [*section.summary, *section.appendix, section.answers]
              if isinstance(b, (Table, Paragraph))][1:]
    committed = committed_text("results/families/report.md") + committed_text("results/families/appendix.md")
    assert len(blocks) > 20
    for block in blocks:
        text = Document("x", [block]).markdown(tmp_path).split("\n", 2)[2]
        assert text.strip() in committed, text[:300]


def test_a_difference_exactly_at_the_margin_is_decided_and_one_just_under_it_is_a_tie():
    """The documented rule: a difference of at least the margin is a win (or a loss)."""
    from redbench.reporting.family_stats import win_tie_loss

    def counts(*args, **kwargs):
        got = win_tie_loss(*args, **kwargs)
        return got.wins, got.ties, got.losses

    assert counts(np.array([1e-4, -1e-4]), 1e-4) == (1, 0, 1)
    assert counts(np.array([0.99e-4, -0.99e-4, 0.0]), 1e-4) == (0, 3, 0)
    assert counts(np.array([1e-4, -1e-4]), 1e-4, higher_is_better=False) == (1, 0, 1)


def test_repeats_that_disagree_make_the_instance_neither_clear_nor_executable():
    """An instance with two repeats, the first clear and executable, the second colliding and not executable:
    "all repeats" folds it to not clear and not executable (an "any" fold would call it both)."""
    from redbench.reporting.family_report import _executable_rate
    from redbench.reporting.family_stats import instance_outcomes, wilson

    cells = pd.DataFrame({"scene": ["f#0", "f#0", "f#1", "f#1"], "label": ["m"] * 4, "status": ["ok"] * 4,
                          "repeat": [0, 1, 0, 1], "min_clearance_m": [0.01, -0.002, 0.02, 0.02],
                          "collisions": [0, 3, 0, 0], "max_tracking_error_m": [1e-6] * 4,
                          "initial_clearance_m": [0.05] * 4, "max_H": [1.0] * 4,
                          "executable_as_timed": [1.0, 0.0, 1.0, 1.0]})
    outcomes = instance_outcomes(cells).set_index("scene")
    assert not outcomes.loc["f#0", "clear"] and outcomes.loc["f#1", "clear"]
    assert outcomes.loc["f#0", "repeats"] == 2
    assert _executable_rate(cells) == str(wilson(1, 2))  # f#1 only


def test_a_verdict_resting_on_knife_edge_instances_does_not_survive_dropping_them():
    """40 instances: stepwise clear on all; gpm collides on 12, 10 of them knife-edge for gpm. McNemar on 12
    against 0 discordant pairs: p = 2 · 0.5¹² = 4.9e-4 (significant); on the 30 robust instances, 2 against 0:
    p = 2 · 0.5² = 0.5, so the verdict does not survive; the method rows count 10 knife-edge instances for gpm and
    none for stepwise."""
    from redbench.reporting.family_report import _knife_edge_table, compared_families

    rows = []
    for i in range(40):
        for label in ("stepwise", "gpm"):
            hit = label == "gpm" and i < 12
            rows.append({"scene": f"fam#{i}", "method": label, "label": label, "params": "{}", "repeat": 0,
                         "status": "ok", "message": "", "min_clearance_m": -0.001 if hit else 0.01,
                         "collisions": 3.0 if hit else 0.0, "max_tracking_error_m": 1e-6,
                         "initial_clearance_m": 0.05, "max_H": 1.0, "knife_edge": label == "gpm" and i < 10,
                         "probe_max_dq": 1e-9})
    cells = pd.DataFrame(rows)
    comparisons, adjusted, _ = compared_families(cells)
    (fc,) = comparisons
    (binary,) = fc.collision_free
    assert binary.p == pytest.approx(2 * 0.5**12)
    table = _knife_edge_table(fc, adjusted)
    by_name = {row[0]: row for row in table.rows}
    assert by_name["gpm"][1].startswith("10 knife-edge, 0 diverged of 40")
    assert by_name["stepwise"][1].startswith("0 knife-edge, 0 diverged of 40")
    pair = by_name["stepwise vs gpm"]
    assert pair[1] == "10 of 40 dropped" and pair[3] == "0.5" and pair[5] == "does NOT survive"


def test_a_confirmatory_run_prints_its_verdicts_beside_the_exploratory_runs(tmp_path):
    """Two synthetic stores side by side: the exploratory `families` (instances 0–19: gpm collides on 12, stepwise
    never) and the confirmatory one (instances 5000–5019: gpm collides on 2). McNemar by hand: 12 against 0 gives
    2 · 2⁻¹² = 4.9e-4 (with 2 tests, Holm 9.8e-4: stepwise clear more often); 2 against 0 gives 0.5, and beside
    the clearance test's 0.5 Holm makes it 1 (no difference shown). The confirmatory report names its design and
    prints both verdicts, and that they differ."""
    from redbench.reporting.document import Document
    from redbench.reporting.family_report import family_section
    from redbench.reporting.results_view import ResultsView
    from tests.synthetic import make_series, write_store

    def cells(start: int, colliding: int):
        out = []
        for i in range(start, start + 20):
            scene = f"planar3r-near-path#{i}"
            out.append((scene, "stepwise", {}, make_series(np.zeros((5, 3))), "ok"))
            series = make_series(np.zeros((5, 3)))
            if i - start < colliding:
                series = dataclasses.replace(series, clearance=np.full(5, -0.002), contacts=np.ones(5))
            out.append((scene, "gpm", {}, series, "ok"))
        return out

    write_store(tmp_path / "families", cells(0, 12))
    write_store(tmp_path / "confirmatory", cells(5000, 2), environment={"confirms": "families"})
    view = ResultsView(tmp_path / "confirmatory")
    try:
        blocks = family_section(view.cells, tmp_path, None, None, view)
    finally:
        view.close()
    text = Document("x", blocks.summary).markdown(tmp_path)
    assert "This run is confirmatory" in text and "planar3r-near-path 20 instances (#5000–#5019)" in text
    row = next(line for line in text.splitlines() if line.startswith("| planar3r-near-path | completed"))
    assert "stepwise completes clear more often (n = 20, Holm p 0.00098)" in row
    assert "no difference shown (n = 20, Holm p 1)" in row and row.rstrip().endswith("| no |")
    assert mcnemar_exact(12, 0) == pytest.approx(2 * 0.5**12)
