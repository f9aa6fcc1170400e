"""Every method's shortfall against the certified achievable trajectory of a hand-made scene without a 1-D
self-motion manifold (``redbench.analysis.certified_bound``, stored by ``redbench best``): a lower bound on the
best achievable min clearance after q0, so a method's shortfall says at least how far it is from the best.

A cell is *comparable* when it tracks the path exactly (``EXACT_TRACKING_M``, as the certified trajectory does) and
keeps every step within its velocity limit (as the certified trajectory does); the others are shown, flagged. A
comparable cell above the bound is said to be: the bound is a local optimum from a few starts, not the best.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from redbench.analysis.certified_bound import OBJECTIVE, WINDOW
from redbench.problem.instance_names import family_of
from redbench.reporting.best_gaps import median_mm, off_the_path, too_fast
from redbench.reporting.document import Table


def stored_certified(view) -> dict[str, dict]:
    """scene → its stored certified trajectory (a finite value only)."""
    return {row["scene"]: row for row in view.store.optima() if row["objective"] == OBJECTIVE
            and row["value"] is not None and np.isfinite(row["value"])}


OTHER_SAMPLES = "other samples (its own period): not compared"


def _comparable(r, best: dict) -> str:
    """Whether cell ``r`` is compared with the certified trajectory ``best``: "yes", or why not (other samples,
    off the path, too fast)."""
    if r.steps != len(best["clearance"]) - 1:
        return OTHER_SAMPLES
    return off_the_path(r, "it may pass the bound") or too_fast(r, "it may pass the bound") or "yes"


def certified_blocks(view, cells: pd.DataFrame) -> list[Table]:
    """Per hand-made scene of the run with a certified trajectory: the bound and every method's shortfall."""
    certified = {s: row for s, row in stored_certified(view).items() if family_of(s) == s and s in set(cells.scene)}
    blocks = []
    for scene in sorted(certified):
        best = certified[scene]
        value, c0 = best["value"], float(best["clearance"][0])
        mine = cells[(cells.scene == scene) & (cells.status == "ok")]
        rows = []
        for r in mine.groupby("label", sort=True).first().reset_index().itertuples(index=False):
            why = _comparable(r, best)
            if why == OTHER_SAMPLES:
                rows.append([r.label, "–", "–", why])
                continue
            after = float(r.min_clearance_after_q0_m)
            shortfall = value - after
            if why == "yes" and shortfall < -1e-9:
                why += (f"; ABOVE the certified bound by {-shortfall * 1e3:.3g} mm: a better trajectory than the "
                        "optimiser's exists (the bound is a local optimum, not the best)")
            rows.append([r.label, f"{after * 1e3:.4g}", f"{shortfall * 1e3:.3g}", why])
        blocks.append(Table(
            f"Scene {scene}: at least this good is achievable. No 1-D self-motion manifold here, so no dynamic "
            f"programme: a trajectory optimisation (SLSQP over windows of {WINDOW} samples, from {best['grid']} "
            "starting trajectories), replayed through the harness, tracks the path within 1 nm with every joint "
            f"within its limits and every step within its velocity limit ({best['limits_source']}): min clearance "
            f"after q0 {value * 1e3:.4g} mm. The best after q0 is at least this, and the best over every sample at "
            f"least {min(c0, value) * 1e3:.4g} mm (q0's own clearance is {c0 * 1e3:.4g} mm). Each method's "
            "shortfall is the bound − its min clearance after q0: it is at least that far from the best (negative: "
            "it did better than the optimiser found)",
            ["method", "min clearance after q0 [mm]", "shortfall [mm]",
             "comparable (tracks exactly, within the step limits)"], rows))
    return blocks


def family_certified_blocks(family: str, view, cells: pd.DataFrame) -> list[Table]:
    """A family's shortfalls against the certified bounds of its instances that have one (``redbench best
    --instances N``): per method the instances, how many cells are comparable, the median shortfall of those with
    its 95 % order-statistic interval, of all, and how many comparable cells are above the bound."""
    certified = {s: row for s, row in stored_certified(view).items() if family_of(s) == family}
    mine = cells[cells.scene.isin(certified) & (cells.status == "ok")]
    if mine.empty:
        return []
    rows = []
    for label, group in sorted(mine.groupby("label"), key=lambda kv: kv[0]):
        shortfall = np.array([certified[r.scene]["value"] - float(r.min_clearance_after_q0_m)
                              for r in group.itertuples(index=False)])
        comparable = np.array([_comparable(r, certified[r.scene]) == "yes" for r in group.itertuples(index=False)],
                              bool)
        rows.append([label, str(group.scene.nunique()), str(int(comparable.sum())),
                     median_mm(pd.Series(shortfall[comparable])), median_mm(pd.Series(shortfall)),
                     str(int(np.count_nonzero(shortfall[comparable] < -1e-9))) if comparable.any() else "–"])
    starts = sorted({int(row["grid"]) for row in certified.values()})
    return [Table(
        f"Family {family}: shortfall against the certified achievable trajectory on the {len(certified)} instances "
        f"with one (no 1-D manifold: a trajectory optimisation from {'/'.join(map(str, starts))} starts, replayed "
        "through the harness; a lower bound on the best min clearance after q0, so a shortfall says at least how far "
        "a method is from the best); comparable: tracks exactly and within the step limits; the median shortfall of "
        "the comparable cells with its 95 % order-statistic interval, and of all; comparable cells above the bound "
        "(a better trajectory than the optimiser's, not an error)",
        ["method", "instances", "comparable", "median shortfall [mm]", "median shortfall, all [mm]",
         "above the bound"], rows)]
