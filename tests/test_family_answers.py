"""The families' lines of "What this run shows", on hand-made family cells: the collision-free leader over the
instances every method ran, the paired verdicts in words with McNemar's exact p and Holm recomputed by hand,
a continuous outcome's leaders over the instances every method finished, and ties named as ties."""

import math

import pandas as pd

from redbench.reporting.family_report import compared_families


def _cell(scene, label, **over):
    base = {"scene": scene, "label": label, "status": "ok", "repeat": 0, "on_path": 1, "stalled": 0,
            "collisions": 0, "min_clearance_m": 0.05, "initial_clearance_m": 0.1, "max_H": 1.0,
            "max_tracking_error_m": 1e-12, "velocity_variation": 1.0, "joint_travel_per_m": 1.0,
            "median_step_s": 1e-4, "executable_as_timed": float("nan"), "diagnostics": {}}
    return {**base, **over}


def _family() -> pd.DataFrame:
    """40 instances: stepwise clear on all; gpm collides on 12 of them; qp ran only the first 20, clear on all,
    and its max error is 2 mm (the others 1e-12 m), its step 50 µs (the others 100 µs)."""
    rows = []
    for i in range(40):
        scene = f"fam#{i}"
        rows.append(_cell(scene, "stepwise", min_clearance_m=0.05))
        rows.append(_cell(scene, "gpm", **({"min_clearance_m": -0.01, "collisions": 3} if i < 12 else {})))
        if i < 20:
            rows.append(_cell(scene, "qp", max_tracking_error_m=2e-3, median_step_s=5e-5))
    return pd.DataFrame(rows)


def test_the_familys_answers_by_hand():
    from redbench.reporting.family_answers import family_answers_table

    comparisons, adjusted, margin = compared_families(_family())
    (row,) = family_answers_table(comparisons, adjusted, margin, 0.05).rows
    header = family_answers_table(comparisons, adjusted, margin, 0.05).header
    got = dict(zip(header, row))
    assert got["family"] == "fam"
    # every method ran the first 20 instances; gpm collided on 12 of them
    assert got["compared on"] == "20 instances × 3 methods; 20 where every method finished"
    assert got["completed and collision free"] == "qp, stepwise (100 % of 20 instances; next gpm 40 %)"
    # McNemar, stepwise vs gpm over 40 instances: 12 discordant, all one way: p = 2 · 0.5^12; stepwise vs qp: no
    # discordant pair, p = 1. Holm over the section's tests (2 collision free + 2 clearance)
    p_gpm = 2 * 0.5 ** 12
    raw = [p_gpm, 1.0, 2 * 0.5 ** 12, 1.0]  # clearance: stepwise wins the same 12 instances by 60 mm
    holm = sorted(raw)
    first = min(1.0, 4 * holm[0])
    assert f"stepwise > gpm (30.0 pp, n 40, Holm p {first:.2g})" in got["collision free, paired"]
    assert "stepwise ~ qp (no difference shown, n 20)" in got["collision free, paired"]
    assert got["min clearance, paired"].startswith("stepwise > gpm (stepwise wins / ties / loses 12 / 28 / 0")
    assert "stepwise ~ qp (a tie: every difference under the margin, n 20)" in got["min clearance, paired"]
    # tracking over the 20 common instances every method finished: gpm and stepwise 1e-9 mm tie; qp 2 mm is out
    assert got["tracks best"] == "gpm, stepwise (1e-09 mm max error)"
    assert got["cheapest step"] == "qp (50 µs median step)"
    assert got["smoothest"].startswith("all 3 tie")
    assert got["executable as timed"].startswith("not available")
    assert math.isclose(p_gpm, comparisons[0].collision_free[0].p)
