"""A report's first section, "What this run shows", read off a hand-made table of cells: the leader of each
outcome among the ranked rows, ties within the practical margin named as ties, a column where every ranked row
ties said so, and the rows kept out of the ranking (a collision, a failure) named."""

import pandas as pd

from redbench.reporting.answers import answers_table


def _cells() -> pd.DataFrame:
    base = {"scene": "s", "status": "ok", "on_path": 1, "stalled": 0, "collisions": 0, "velocity_variation": 1.0,
            "joint_travel_per_m": 2.0, "median_step_s": 1e-4, "executable_as_timed": 1.0}
    rows = [
        {**base, "label": "a", "max_tracking_error_m": 1e-6, "min_clearance_m": 0.0500, "median_step_s": 5e-5},
        {**base, "label": "b", "max_tracking_error_m": 2e-3, "min_clearance_m": 0.0505, "executable_as_timed": 0.0},
        {**base, "label": "c", "max_tracking_error_m": 1e-9, "min_clearance_m": 0.0900, "collisions": 3},
        {**base, "label": "d", "status": "failed", "max_tracking_error_m": None, "min_clearance_m": None},
        {**base, "label": "e", "max_tracking_error_m": 5e-3, "min_clearance_m": 0.0300},
    ]
    return pd.DataFrame(rows)


def test_leaders_ties_and_the_rows_left_out_by_hand():
    (row,) = answers_table(_cells(), ["s"]).rows
    scene, tracks, clearance, smooth, travel, step, executable, left_out = row
    assert scene == "s"
    # c tracks best (1e-9 m) but collided: not ranked; of a, b and e, a's 1e-6 m (0.001 mm) leads
    assert tracks == "a (0.001 mm max error)"
    # a 50.0 mm and b 50.5 mm: within the 1 mm margin, a tie at the top (the best printed); e's 30 mm is not;
    # c's 90 mm does not count
    assert clearance == "a, b (50.5 mm min clearance)"
    assert smooth == "all 3 tie" and travel == "all 3 tie"  # equal values: the column separates nothing
    assert step == "a (50 µs median step)"
    assert executable == "a, e"  # b is not executable as timed
    assert left_out.startswith("2 not ranked") and "c" in left_out and "d" in left_out


def test_a_scene_with_no_ranked_row_says_so():
    cells = _cells()
    cells["collisions"] = 1
    (row,) = answers_table(cells, ["s"]).rows
    assert row[1:7] == ["–"] * 6 and row[7].startswith("no row ranked")


def test_many_leaders_are_named_by_the_rows_they_leave_out():
    """Five ranked rows, four within 0.1 mm of the best max error and one 1 mm behind: "all but e"."""
    cells = pd.DataFrame([{"scene": "s", "label": name, "status": "ok", "on_path": 1, "stalled": 0, "collisions": 0,
                           "max_tracking_error_m": error, "min_clearance_m": 0.05, "velocity_variation": 1.0,
                           "joint_travel_per_m": 1.0, "median_step_s": 1e-4, "executable_as_timed": float("nan")}
                          for name, error in (("a", 1e-12), ("b", 2e-5), ("c", 5e-5), ("d", 9e-5), ("e", 1.1e-3))])
    (row,) = answers_table(cells, ["s"]).rows
    assert row[1] == "all but e (1e-09 mm max error)"
    assert row[6].startswith("not available")
