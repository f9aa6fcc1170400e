"""Rankings among comparable cells only, ties bold: the per-scene table and the summary on hand-made cells."""

import math

import pandas as pd

from redbench.reporting.comparable import comparable, marks, tied_best
from redbench.reporting.pooled import summary_table
from redbench.reporting.report import scene_table


def cells(rows):
    base = {"scene": "s", "status": "ok", "diagnostics": {}, "on_path": 1, "stalled": 0, "collisions": 0,
            "max_tracking_error_m": 1e-6, "min_clearance_m": 0.05, "velocity_variation": 1.0,
            "joint_travel_per_m": 1.0, "median_step_s": 1e-4}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_a_stalled_or_off_path_cell_is_shown_marked_and_never_best():
    table = cells([
        {"label": "a", "velocity_variation": 2.0, "min_clearance_m": 0.040},
        {"label": "b", "velocity_variation": 3.0, "min_clearance_m": 0.0395},  # within 1 mm of a: tied
        {"label": "c", "velocity_variation": 4.0, "min_clearance_m": 0.030},
        {"label": "held", "velocity_variation": 0.0, "min_clearance_m": 0.09, "stalled": 1,
         "diagnostics": {"library_failures": 200.0}},
        {"label": "off", "velocity_variation": 0.5, "min_clearance_m": 0.08, "on_path": 0,
         "max_tracking_error_m": 0.157},
        {"label": "failed", "status": "failed"},
        {"label": "through", "velocity_variation": 0.1, "min_clearance_m": -0.01, "collisions": 7},
    ])
    assert list(comparable(table)) == [True, True, True, False, False, False, True]
    assert marks(table[table.label == "held"]) == ["stalled", "200 library failures"]
    t = scene_table(table, "s")
    header = t.header
    rows = {r[0]: dict(zip(header, r)) for r in t.rows}
    clearance, variation = "min clearance [mm]", "velocity variation [rad/s]"
    assert rows["a"][clearance] == "**40**" and rows["b"][clearance] == "**39.5**"  # a tie within the margin
    assert rows["a"][variation] == "**2**" and rows["b"][variation] == "3"
    for label in ("held", "off", "through"):  # stalled, off the path, colliding: never bold
        assert not any("**" in v for v in rows[label].values()), label
    assert "stalled" in rows["held"]["cells"] and "off the path" in rows["off"]["cells"]
    summary = {r[0]: r for r in summary_table(table).rows}
    # velocity variation SGM: the non-comparable cells count at 10 × the worst comparable value (4): not best
    col = summary_table(table).header.index("velocity variation (SGM ratio)")
    # (the colliding row stays comparable there: the summary gives its collision-free share beside the ratios)
    assert summary["through"][col] == "1" and float(summary["a"][col]) > 1
    worst = float(summary["c"][col])
    assert float(summary["held"][col]) > worst and float(summary["off"][col]) > worst
    assert summary["through"][summary_table(table).header.index("collision free")] == "0%"
    assert summary["held"][summary_table(table).header.index("comparable")] == "0%"


def test_ties_by_hand():
    shown = lambda v: f"{v:.3g}"  # noqa: E731
    assert tied_best([1.0, 1.0004, 2.0], True, None, shown) == {0, 1}  # the same printed value
    assert tied_best([40.0, 39.5, 30.0], False, 1.0, shown) == {0, 1}  # within 1 mm of the best
    assert tied_best([40.0, 39.5], False, 1.0, shown) == set()  # every row ties: none bold
    assert tied_best([None, math.nan, 3.0], True, None, shown) == {2}
    assert tied_best([None, None], True, None, shown) == set()
