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
from redbench.reporting.best_gaps import off_the_path, too_fast
from redbench.reporting.document import Table


def stored_certified(view) -> dict[str, dict]:
    """scene → its stored certified trajectory (a finite value only)."""
    return {row["scene"]: row for row in view.store.optima() if row["objective"] == OBJECTIVE
            and row["value"] is not None and np.isfinite(row["value"])}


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
            if r.steps != len(best["clearance"]) - 1:
                rows.append([r.label, "–", "–", "other samples (its own period): not compared"])
                continue
            after = float(r.min_clearance_after_q0_m)
            shortfall = value - after
            why = off_the_path(r, "it may pass the bound") or too_fast(r, "it may pass the bound") or "yes"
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
