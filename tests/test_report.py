import math
import re
import shutil
import sqlite3

import numpy as np
import pandas as pd
import pytest

from redbench.cli import main
from redbench.reporting.claims import FAILS, HOLDS, MISSING
from redbench.reporting.compare import compare
from redbench.reporting.report import build_report
from redbench.reporting.sgm import normalised_sgm, shifted_geometric_mean
from redbench.running.export import export
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from tests.synthetic import claims_of, make_series, plant_regression, write_store

RAMP = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])


def test_claim_verdicts_follow_the_stored_figures(tmp_path):
    smooth = RAMP
    jumpy = RAMP.copy()
    jumpy[5:] += 0.5  # a jump of joint velocity
    write_store(tmp_path / "fails", [
        ("paper-s2", "stepwise", {}, make_series(smooth), "ok"),
        ("paper-s2-lambda40", "stepwise", {}, make_series(jumpy), "ok"),
        ("paper-s1", "stepwise", {}, make_series(smooth, h=[5, 1, 2, 1, 1, 1, 1, 1, 1, 1, 1]), "ok"),
    ])
    claims = claims_of(tmp_path / "fails")
    assert claims["4"].verdict == FAILS  # λ = 40 fluctuates more here
    assert claims["3"].verdict == FAILS and "rises at 1 of 10 steps" in claims["3"].measured
    assert claims["1"].verdict == MISSING  # window and the others are missing
    write_store(tmp_path / "holds", [
        ("paper-s2", "stepwise", {}, make_series(jumpy), "ok"),
        ("paper-s2-lambda40", "stepwise", {}, make_series(smooth), "ok"),
        ("paper-s1", "stepwise", {}, make_series(smooth, h=[5, 4, 3, 2, 1, 0, 0, 0, 0, 0, 0]), "ok"),
    ])
    claims = claims_of(tmp_path / "holds")
    assert claims["4"].verdict == HOLDS and claims["3"].verdict == HOLDS


def test_claim_gpm_period_and_runtime_from_synthetic_cells(tmp_path):
    cells = [("paper-gpm", "gpm-adaptive", {"period": p, "psi": -1.0}, make_series(RAMP, error=e), "ok")
             for p, e in ((0.01, 1e-4), (0.005, 5e-5), (0.001, 1e-5))]
    write_store(tmp_path / "s", cells)
    claim = claims_of(tmp_path / "s")["5"]
    assert claim.verdict == FAILS and "1 ms: final error 0.01 mm" in claim.measured
    cells = [("paper-gpm", "gpm-adaptive", {"period": p, "psi": -1.0}, make_series(RAMP, error=e), "ok")
             for p, e in ((0.01, 1e-5), (0.005, 5e-5), (0.001, 1e-4))]
    write_store(tmp_path / "t", cells)
    assert claims_of(tmp_path / "t")["5"].verdict == HOLDS


def test_shifted_geometric_mean_by_hand():
    values, shift = [1.0, 4.0, 16.0], 1.0
    expected = math.exp((math.log(2) + math.log(5) + math.log(17)) / 3) - 1
    assert shifted_geometric_mean(values, shift) == pytest.approx(expected)
    ratios = normalised_sgm({"a": [1.0, 1.0], "b": [3.0, 7.0]}, shift=1.0)
    assert ratios["a"] == 1.0
    assert ratios["b"] == pytest.approx(math.sqrt(4 * 8) / 2)
    assert normalised_sgm({"a": [0.0], "b": [1.0]}, shift=1.0)["b"] == pytest.approx(2.0)


SMALL = """
name = "small"
timing_repeats = 0
[[groups]]
scenes = ["paper-s1", "paper-s2"]
methods = ["stepwise", "gpm"]
"""


@pytest.fixture(scope="module")
def small_store(tmp_path_factory):
    root = tmp_path_factory.mktemp("small")
    (root / "small.toml").write_text(SMALL)
    run_matrix(load_matrix(root / "small.toml"), root / "a", progress=False)
    return root


def test_compare_flags_a_planted_regression(small_store, tmp_path):
    a, b = small_store / "a", tmp_path / "b"
    shutil.copytree(a, b)
    plant_regression(b, "paper-s2", "gpm", "max_tracking_error_m", 1.5)
    with sqlite3.connect(b / "results.sqlite") as conn:
        conn.execute("DELETE FROM cells WHERE scene = 'paper-s1' AND method = 'gpm'")
    result = compare(a, b)
    assert list(zip(result.regressions.scene, result.regressions.method, result.regressions.metric)) == [
        ("paper-s2", "gpm", "max_tracking_error_m")]
    assert list(result.only_a.method) == ["gpm"] and result.only_b.empty
    assert main(["compare", str(a), str(b)]) == 0
    assert main(["compare", str(a), str(b), "--fail-on-regression"]) == 1
    assert main(["compare", str(a), str(a), "--fail-on-regression"]) == 0


def test_report_is_written_from_the_store_alone(small_store):
    md, html = build_report(small_store / "a")
    text = md.read_text()
    for title in ("**Run**", "**Claims of Yao, Zhao & Huang (2010), tested on this run**",
                  "**Summary over the ", "**Scene paper-s1: median over repeats", "## Failures"):
        assert title in text
    assert not (small_store / "a" / "appendix.md").exists()  # no family: one file
    assert "| 7a | The scale factor k" in text and "not measured" in text
    page = html.read_text()
    assert re.findall(r"src='([^']{0,22})", page) and all(s.startswith("data:image/png;base64,")
                                                        for s in re.findall(r"src='([^']{0,22})", page))
    assert "<table>" in page and (small_store / "a" / "figures" / "fig06_configurations_s1.png").is_file()


def claim_rows(report_md: str) -> dict[str, tuple[str, str]]:
    """Claim number -> (measured, verdict) from a report's claims table."""
    rows = {}
    for line in report_md.splitlines():
        cells = [c.strip() for c in line.strip("|").split(" | ")]
        if len(cells) == 5 and re.fullmatch(r"\d+[ab]?", cells[0]):
            rows[cells[0]] = (cells[3], cells[4])
    return rows


@pytest.mark.slow
@pytest.mark.reproduction
def test_committed_paper_results_are_reproduced(tmp_path):
    from tests.committed import assert_same_non_timing, committed_csv, committed_text

    committed = committed_csv("results/paper/cells.csv")
    matrix = load_matrix("paper")
    run_matrix(matrix, tmp_path / "paper", progress=False)
    export(tmp_path / "paper", csv=tmp_path / "cells.csv")
    fresh = pd.read_csv(tmp_path / "cells.csv")
    assert_same_non_timing(fresh, committed)
    # the claims as reported: every verdict and measured figure but the runtime claim's (timing: it
    # may flip between runs), of which the deterministic part is the number of corrections
    build_report(tmp_path / "paper")
    old = claim_rows(committed_text("results/paper/report.md"))
    new = claim_rows((tmp_path / "paper" / "report.md").read_text())
    assert set(old) == set(new) and len(old) >= 8
    for number in set(old) - {"6"}:
        assert new[number] == old[number], number
    assert "(200 corrections in 200 samples)" in new["6"][0] and "0.1 mm: 0 corrections in 200 samples" in new["6"][0]


def test_compare_two_methods_of_one_store_pairs_them_per_scene(tmp_path):
    """gpm and qp with the same trajectory on two scenes tie on every metric; qp's max joint speed planted at
    twice gpm's on paper-s1 and half on paper-s2: one worse, one better, median B − A = (x1 − x2/2) / 2 with x
    gpm's values (by hand), and the worse pair is named."""
    import numpy as np

    from tests.synthetic import make_series, write_store

    ramp = np.linspace(0, 1, 11)[:, None] * np.array([[0.1, 0.2, 0.3]])
    store = write_store(tmp_path / "s", [(scene, method, {}, make_series(ramp * k), "ok")
                                         for scene, k in (("paper-s1", 1.0), ("paper-s2", 2.0))
                                         for method in ("gpm", "qp")])
    plant_regression(store, "paper-s1", "qp", "max_joint_speed", 2.0)
    plant_regression(store, "paper-s2", "qp", "max_joint_speed", 0.5)
    from redbench.reporting.compare import compare_methods, describe_methods

    changes = compare_methods(store, "gpm", "qp")
    error = changes[changes.metric == "max_joint_speed"].set_index("scene")
    assert list(error.regression) == [True, False] and list(error.better) == [False, True]
    x1, x2 = error.a["paper-s1"], error.a["paper-s2"]
    assert x1 > 0 and x2 > 0
    others = changes[changes.metric != "max_joint_speed"]
    assert not others.regression.any() and not others.better.fillna(False).astype(bool).any()
    text = describe_methods(changes, "gpm", "qp", 0.05)
    row = next(line for line in text.splitlines() if line.split()[:1] == ["max_joint_speed"])
    assert row.split()[1:5] == ["2", "1", "1", "0"]
    assert float(row.split()[5]) == pytest.approx((x1 - x2 / 2) / 2, rel=1e-3)
    assert "B worse: paper-s1#0 max_joint_speed" in text
    assert main(["compare", str(store), "--methods", "gpm", "qp", "--fail-on-regression"]) == 1
    assert main(["compare", str(store), "--methods", "gpm", "nope"]) == 2
    assert main(["compare", str(store)]) == 2
