"""The pooled summary's scene set: a row never counts over scenes another row did not run. Hand-made cells:
the coverage rule on hand-made scenes (the rows left out named), a family pooled over its common instances,
and the shifted geometric mean recomputed by hand over exactly those scenes."""

import math

import pandas as pd

from redbench.reporting.pooled import common_instances, pooled_scenes, summary_table


def _cells(plan: dict[str, list[str]], variation: dict[tuple[str, str], float] | None = None) -> pd.DataFrame:
    base = {"status": "ok", "on_path": 1, "stalled": 0, "collisions": 0, "max_tracking_error_m": 1e-6,
            "min_clearance_m": 0.05, "joint_travel_per_m": 1.0, "median_step_s": 1e-4}
    return pd.DataFrame([{**base, "label": label, "scene": scene,
                          "velocity_variation": (variation or {}).get((label, scene), 1.0)}
                         for label, scenes in plan.items() for scene in scenes])


def test_the_scene_set_covering_most_row_scene_pairs_is_pooled_and_the_rest_named():
    # a and b ran s1..s3 (2 rows × 3 scenes = 6 pairs); c ran s1 only (3 rows × 1 = 3); d ran s1, s2 (3 × 2 = 6,
    # a tie on pairs broken by rows: 3 rows over {s1, s2})
    cells = _cells({"a": ["s1", "s2", "s3"], "b": ["s1", "s2", "s3"], "c": ["s1"]})
    assert pooled_scenes(cells) == (["a", "b"], frozenset({"s1", "s2", "s3"}), ["c"])
    cells = _cells({"a": ["s1", "s2", "s3"], "b": ["s1", "s2", "s3"], "d": ["s1", "s2"]})
    assert pooled_scenes(cells) == (["a", "b", "d"], frozenset({"s1", "s2"}), [])
    table = summary_table(_cells({"a": ["s1", "s2", "s3"], "b": ["s1", "s2", "s3"], "c": ["s1"]}))
    assert [r[0] for r in table.rows] == ["a", "b"] and "Left out" in table.title and "c (1 scene)" in table.title
    assert table.title.startswith("Summary over the 3 scenes every row ran")


def test_a_skipped_cell_does_not_count_as_run():
    cells = _cells({"a": ["s1", "s2"], "b": ["s1", "s2"]})
    cells.loc[(cells.label == "b") & (cells.scene == "s2"), "status"] = "skipped"
    assert common_instances(cells) == frozenset({"s1"})


def test_a_familys_summary_is_over_the_instances_every_row_ran_by_hand():
    """a ran f#0..f#3, b f#0..f#1: over f#0 and f#1 only; b's velocity variation 2 and 8 against a's 1 and 1:
    the ratio is (sgm_b + s) / (sgm_a + s), sgm = exp(mean log(v + s)) − s, s = 1e-3. Counting a's f#2 and
    f#3 (where b did not run) with a value 100 would change a's figure: it must not."""
    variation = {("b", "f#0"): 2.0, ("b", "f#1"): 8.0, ("a", "f#2"): 100.0, ("a", "f#3"): 100.0}
    cells = _cells({"a": ["f#0", "f#1", "f#2", "f#3"], "b": ["f#0", "f#1"]}, variation)
    common = common_instances(cells)
    assert common == frozenset({"f#0", "f#1"})
    table = summary_table(cells, common, what="instances")
    column = table.header.index("velocity variation (SGM ratio)")
    rows = {r[0]: r for r in table.rows}
    s = 1e-3
    sgm_b = math.exp((math.log(2 + s) + math.log(8 + s)) / 2) - s
    assert float(rows["b"][column]) == float(f"{(sgm_b + s) / (1 + s):.3g}")  # 4.0 by hand
    assert rows["a"][column] == "1" and rows["a"][1] == "2" and rows["b"][1] == "2"
    assert table.title.startswith("Summary over the 2 instances every row ran")
