"""The scene files' stepwise and GPM gains are the declared sweep rule's picks (bench/analysis/gain_sweep.py), read
from the committed record (robots/scenes/gain-sweep.csv as git HEAD holds it), the rule recomputed here by hand;
and two of the record's rows reproduced through the harness."""

import tomllib
from pathlib import Path

import pytest

from redbench.analysis.gain_sweep import GRIDS, SWEPT_SCENES, read_record, sweep
from tests.committed import committed_text

ROOT = Path(__file__).parents[1]
RECORD = "robots/scenes/gain-sweep.csv"


def rule_by_hand(rows) -> float:
    """Finished, max joint step ≤ 0.2, max tracking error ≤ 1 cm; the largest min d_min to 0.1 mm, then the
    smallest |k|."""
    ok = [r for r in rows if not r.message and r.max_joint_step <= 0.2 and r.max_tracking_error_m <= 0.01]
    best = max(round(r.min_dmin_m, 4) for r in ok)
    return min((r.k for r in ok if round(r.min_dmin_m, 4) == best), key=abs)


@pytest.mark.parametrize("scene", SWEPT_SCENES)
def test_each_scene_files_gains_are_the_rules_interior_pick(scene):
    rows = read_record(committed_text(RECORD))
    gains = tomllib.loads((ROOT / "robots" / "scenes" / f"{scene}.toml").read_text())["methods"]
    for method, grid in GRIDS.items():
        mine = [r for r in rows if r.scene == scene and r.method == method]
        assert sorted(r.k for r in mine) == sorted(grid), f"{scene} {method}: the record's grid is not the declared one"
        k = rule_by_hand(mine)
        assert abs(k) < max(abs(g) for g in grid), f"{scene} {method}: the pick k = {k:g} is at the grid's edge"
        assert gains[method]["k"] == k, f"{scene}.toml [methods.{method}] k = {gains[method]['k']:g}, the rule's {k:g}"


def test_the_record_reproduces_through_the_harness():
    rows = {(r.scene, r.method, r.k): r for r in read_record(committed_text(RECORD))}
    for method, k in (("stepwise", 0.3), ("gpm", -5.0)):
        (fresh,) = sweep("panda-pose", method, grid=(k,))
        kept = rows[("panda-pose", method, k)]
        for field in ("min_dmin_m", "max_tracking_error_m", "max_joint_step"):
            assert getattr(fresh, field) == pytest.approx(getattr(kept, field), rel=1e-6, abs=1e-12), field
