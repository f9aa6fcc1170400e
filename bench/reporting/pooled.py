"""The pooled summary across scenes: per row (a method and its parameters), success, comparable and
collision-free shares and the normalised shifted geometric means (``reporting.sgm``) of the metrics that do
not depend on the sampling period, over one scene set that every row of the table ran.

Which scenes are pooled (``pooled_scenes``): a ratio of shifted geometric means compares two rows only over
the same scenes, so a row never counts over scenes another row did not run.

- Hand-made scenes are not exchangeable (each is its own question), so leaving one out changes what the
  table measures. Among the scene sets the rows ran, the table pools the one that covers the most
  (row, scene) pairs: the rows that ran at least that set, over exactly that set; a row that ran fewer scenes
  is left out of the table and named under it (its own scenes are in the per-scene tables).
- A family's instances are exchangeable draws from one distribution, so the instances every row ran are a
  smaller sample of the same question: a family's table pools every row over the instances all of them ran
  (``common_instances``).
"""

from __future__ import annotations

import pandas as pd

from redbench.reporting.comparable import comparable
from redbench.reporting.document import Table
from redbench.reporting.formatting import fmt
from redbench.reporting.sgm import normalised_sgm

# (column, header, shift in the column's SI unit)
# Only metrics that do not depend on the sampling period are pooled across scenes (docs/metrics.md):
# the per-sample ones (velocity fluctuation, RMS joint acceleration) stay in the per-scene tables.
SUMMARY_METRICS = (
    ("max_tracking_error_m", "max error", 1e-6),
    ("velocity_variation", "velocity variation", 1e-3),
    ("joint_travel_per_m", "joint travel", 1e-3),
    ("median_step_s", "median step time", 1e-6),
)
FAILURE_PENALTY = 10.0


def _count(n: int, what: str) -> str:
    return f"{n} {what if n != 1 else what[:-1]}"


def _scene_sets(cells: pd.DataFrame) -> dict[str, frozenset]:
    ran = cells[cells.status != "skipped"]
    return {label: frozenset(g.scene) for label, g in ran.groupby("label")}


def pooled_scenes(cells: pd.DataFrame) -> tuple[list[str], frozenset, list[str]]:
    """The rows to pool, the scenes to pool them over and the rows left out, by the coverage rule of the
    module docstring: among the rows' scene sets S, the one maximising (rows that ran every scene of S) × |S|
    (ties: more rows, then the set's sorted names); the left-out rows sorted."""
    sets = _scene_sets(cells)
    if not sets:
        return [], frozenset(), []

    def coverage(candidate: frozenset) -> tuple:
        rows = sum(candidate <= s for s in sets.values())
        return rows * len(candidate), rows, sorted(candidate)

    best = max(set(sets.values()), key=coverage)
    rows = sorted(label for label, s in sets.items() if best <= s)
    return rows, best, sorted(set(sets) - set(rows))


def common_instances(cells: pd.DataFrame) -> frozenset:
    """The scenes (instances) every row of ``cells`` ran (skipped cells do not count as run)."""
    sets = list(_scene_sets(cells).values())
    return frozenset.intersection(*sets) if sets else frozenset()


def summary_table(cells: pd.DataFrame, scenes: frozenset | None = None, left_out: list[str] | None = None,
                  what: str = "scenes") -> Table:
    """Per method and parameter set (a row of the scene tables), over ``scenes`` (default: ``pooled_scenes``):
    success rate, comparable and collision-free rates and the normalised shifted geometric means. ``left_out``
    names the rows not pooled (default: those ``pooled_scenes`` leaves out); ``what`` names the scenes in the
    title ("scenes", or "instances" for a family)."""
    if scenes is None:
        rows_pooled, scenes, left_out = pooled_scenes(cells)
    else:
        rows_pooled, left_out = sorted(_scene_sets(cells)), list(left_out or [])
    ran = cells[(cells.status != "skipped") & cells.scene.isin(scenes) & cells.label.isin(rows_pooled)]
    ran = ran.assign(_comparable=comparable(ran))
    labels = sorted(ran.label.unique())
    sgm = {}
    for col, _, shift in SUMMARY_METRICS:
        per_label: dict[str, list[float]] = {label: [] for label in labels}
        for _scene, g in ran.groupby("scene"):
            ok = g[g._comparable]
            if ok.empty:
                continue
            penalty = FAILURE_PENALTY * float(ok[col].max())
            for label, gl in g.groupby("label"):
                okl = gl[gl._comparable]
                per_label[label].append(float(okl[col].median()) if not okl.empty else penalty)
        sgm[col] = normalised_sgm({k: v for k, v in per_label.items() if v}, shift)
    rows = []
    for label in labels:
        g = ran[ran.label == label]
        ok = g.status == "ok"
        rows.append([label, str(g.scene.nunique()), str(len(g)), f"{100 * ok.mean():.0f}%",
                     f"{100 * g._comparable.mean():.0f}%", f"{100 * (ok & (g.collisions == 0)).mean():.0f}%"]
                    + [fmt(sgm[col].get(label, float("nan"))) for col, _, _ in SUMMARY_METRICS])
    sets = _scene_sets(cells)
    fewer = ("" if not left_out else f" Left out, as they did not run all these {what} (compare them {what[:-1]} by "
             f"{what[:-1]} in the tables below): " + ", ".join(f"{label} ({_count(len(sets.get(label, ())), what)})"
                                                                 for label in left_out) + ".")
    header = ["method", what, "cells", "success", "comparable", "collision free"] + [
        f"{h} (SGM ratio)" for _, h, _ in SUMMARY_METRICS]
    return Table(f"Summary over the {len(scenes)} {what} every row ran, per method and parameters (success: "
                 "finished; comparable: finished, on the path and not stalled; collision free: finished with no "
                 "sample in contact): shifted geometric mean normalised to the best (1.0 = best; a cell that is not "
                 f"comparable counts at {FAILURE_PENALTY:g} × the worst comparable value on its {what[:-1]}, so it is "
                 "never best; shifts: 1 µm, 1e-3 rad/s, 1e-3 rad/m, 1 µs). Only metrics that do "
                 "not depend on the sampling period are pooled across scenes of different periods: velocity "
                 "variation (total variation of each revolute joint's velocity) and joint travel per metre of path "
                 "stand in for the per-sample velocity fluctuation and RMS acceleration, which are compared within "
                 "a scene only." + fewer, header, rows)
