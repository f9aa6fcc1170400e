"""Every method's gap to the best achievable trajectory of its scene (the optima ``redbench best`` stored beside
the cells, ``redbench.analysis.best_achievable``): per scene a table, over the scenes a summary, per family the
distribution of the gaps.

A cell is *comparable* when it is on the manifold (it tracks exactly: max position and orientation error
≤ ``EXACT_TRACKING_M``, else its configurations are not among the optimum's candidates), on q0's branch of it at
every sample (the optimum is that branch's: a method that changes branch may pass it) and within the step limits
the optimum obeys (``speed_limit_ratio`` ≤ 1): only then is "best − its min clearance ≥ −bound" guaranteed; the
others are shown, flagged, never as beating it. The branch is held by construction by the stepwise method on the
analytic manifold; for any other cell it is checked on its stored series (``branch_of`` at every sample), and a
cell without a stored series is flagged "branch not checked". Only cells at the scene's own samples are
compared (a cell run at its own ``period`` has other samples).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from redbench.analysis.best_achievable import (  # noqa: E402
    CLEARANCE_TOLERANCE_M,
    objective_scale,
    scaled_objective,
)
from redbench.problem.instance_names import family_of  # noqa: E402
from redbench.reporting.document import Figure, Table  # noqa: E402
from redbench.reporting.family_stats import EXACT_TRACKING_M, median_interval  # noqa: E402


def stored_optima(view) -> dict[str, dict]:
    """scene → objective → the stored optimum (``Store.optima``)."""
    optima: dict[str, dict] = {}
    for row in view.store.optima():
        optima.setdefault(row["scene"], {})[row["objective"]] = row
    return {scene: o for scene, o in optima.items() if {"max_min_clearance", "least_criterion"} <= set(o)
            and all(o[k]["value"] is not None and np.isfinite(o[k]["value"]) for k in o)}


def _number(value) -> float:
    """A stored metric as a float, NaN where it is missing (a position task's orientation error, an older store's
    metric); NaN compares false, so a missing figure never flags a cell nor clears it."""
    return float("nan") if value is None or pd.isna(value) else float(value)


def _off_branch(view, r, manifolds: dict) -> str | None:
    """Why cell ``r`` is not known to stay on q0's branch (the flag's text), or None where it does: the stepwise
    method on the analytic manifold holds it by construction; any other cell by ``branch_of`` of its stored
    configurations."""
    import json

    params = json.loads(r.resolved_params) if r.resolved_params else {}
    if r.method == "stepwise" and params.get("manifold", "auto") != "numeric":
        return None
    series = view.store.series(r.key) if view is not None else None
    if series is None:
        return "NO: its branch is not checked (no series stored; on another branch it may pass the best)"
    if r.scene not in manifolds:
        from redbench.problem.catalog import load_problem

        problem = load_problem(r.scene)
        manifolds[r.scene] = problem.robot.manifold(problem.task_space)
    manifold = manifolds[r.scene]
    start = manifold.branch_of(series.q[0])
    for k, q in enumerate(series.q):
        if manifold.branch_of(q) != start:
            return f"NO: leaves q0's branch at sample {k} (the optimum is that branch's; it may pass the best)"
    return None


def off_the_path(r, consequence: str) -> str | None:
    """The flag of a cell that does not track its path exactly (max position or orientation error above
    ``EXACT_TRACKING_M``), followed by ``consequence``; None where it does."""
    error = float(r.max_tracking_error_m)
    if error > EXACT_TRACKING_M or _number(getattr(r, "max_orientation_error_rad", None)) > EXACT_TRACKING_M:
        return f"NO: off the path by {error * 1e3:.3g} mm ({consequence})"
    return None


def too_fast(r, consequence: str) -> str | None:
    """The flag of a cell with a step faster than its velocity limit (``speed_limit_ratio`` > 1, or unknown),
    followed by ``consequence``; None where every step is within it."""
    speed = _number(getattr(r, "speed_limit_ratio", None))
    return None if speed <= 1 + 1e-9 else f"NO: {speed:.3g} × the speed limit ({consequence})"


def cell_gaps(cells: pd.DataFrame, optima: dict[str, dict], view=None) -> pd.DataFrame:
    """Per ok cell of a scene with an optimum, at the scene's samples: ``gap_m`` (best − its min clearance),
    ``h_ratio`` (its Σ H_v over the best's; NaN where the best is 0), ``comparable`` and ``why`` (the flag; the
    branch read from ``view``'s stored series, module docstring)."""
    rows, manifolds = [], {}
    for r in cells[cells.status == "ok"].itertuples(index=False):
        best = optima.get(r.scene)
        if best is None:
            continue
        clear, crit = best["max_min_clearance"], best["least_criterion"]
        if r.steps != len(clear["clearance"]) - 1:
            continue
        speed = _number(getattr(r, "speed_limit_ratio", None))
        off = off_the_path(r, "not on the manifold; it may pass the best") or _off_branch(view, r, manifolds)
        why = off or too_fast(r, "it may pass the best") or "yes"
        sum_h = _number(getattr(r, "sum_H", None))
        after = best.get("max_min_clearance_after_q0")
        mine_after = _number(getattr(r, "min_clearance_after_q0_m", None))
        # H_v at q0 is the same for every method and the optimum (its first term): Σ H_v after q0 is Σ H_v − it
        h0 = float(crit["h"][0]) if len(crit.get("h", ())) else float("nan")
        best_after_h = crit["value"] - h0
        rows.append({"scene": r.scene, "label": r.label, "min_clearance_m": float(r.min_clearance_m),
                     "gap_m": clear["value"] - float(r.min_clearance_m), "sum_H": sum_h,
                     "h_ratio": sum_h / crit["value"] if crit["value"] else float("nan"),
                     "min_clearance_after_q0_m": mine_after,
                     "gap_after_q0_m": after["value"] - mine_after if after else float("nan"),
                     "h_ratio_after_q0": (sum_h - h0) / best_after_h if best_after_h > 0 else float("nan"),
                     "speed_limit_ratio": speed, "on_branch": off is None,
                     "comparable": why == "yes", "why": why, "bound_m": clear["bound"]})
    return pd.DataFrame(rows, columns=["scene", "label", "min_clearance_m", "gap_m", "sum_H", "h_ratio",
                                       "min_clearance_after_q0_m", "gap_after_q0_m", "h_ratio_after_q0",
                                       "speed_limit_ratio", "on_branch", "comparable", "why", "bound_m"])


def best_achievable_blocks(view, cells: pd.DataFrame) -> list:
    """Per hand-made scene with a stored optimum: the best achievable min clearance and Σ H_v, the grid and the
    bound, and every method's gap to them; then a summary over those scenes."""
    optima = {s: o for s, o in stored_optima(view).items() if family_of(s) == s and s in set(cells.scene)}
    gaps = cell_gaps(cells, optima, view)
    blocks = []
    for scene in sorted(optima):
        clear, crit = optima[scene]["max_min_clearance"], optima[scene]["least_criterion"]
        after = optima[scene].get("max_min_clearance_after_q0")
        h0 = float(crit["h"][0])
        mine = gaps[gaps.scene == scene]
        rows = [[g.label, f"{g.min_clearance_m * 1e3:.4g}", f"{g.gap_m * 1e3:.3g}",
                 _mm(g.min_clearance_after_q0_m, 4), _mm(g.gap_after_q0_m, 3), f"{g.sum_H:.4g}",
                 _ratio(g.h_ratio), _ratio(g.h_ratio_after_q0), g.why + _above_note(g, clear, after)]
                for g in mine.groupby("label", sort=True).first().reset_index().itertuples(index=False)]
        others = sorted(set(cells[(cells.scene == scene) & (cells.status == "ok")].label) - set(mine.label))
        rows += [[label, *(["–"] * 7), "other samples (its own period): not compared"] for label in others]
        after_text = ("" if after is None else f"; after q0 (q0's own clearance, {clear['clearance'][0] * 1e3:.4g} mm, "
                      f"left out: every method shares it) {after['value'] * 1e3:.4g} mm (grid {after['grid']}, bound "
                      f"{after['bound'] * 1e3:.2g} mm)")
        blocks.append(Table(
            f"Scene {scene}: the best achievable on its 1-D self-motion manifold (dynamic programming over a θs grid "
            f"on q0's branch, every joint's step within its velocity limit, {clear['limits_source']}): min clearance "
            f"{clear['value'] * 1e3:.4g} mm (grid {clear['grid']}, bound {clear['bound'] * 1e3:.2g} mm){after_text}; "
            f"Σ H_v {crit['value']:.4g} (grid {crit['grid']}, bound {crit['bound']:.2g}), of which H_v at q0 "
            f"{h0:.4g}, the same for every method, so Σ H_v after q0 {crit['value'] - h0:.4g}; each method's gaps "
            "(best − its min clearance, over every sample and after q0) and its Σ H_v over the best's, with and "
            "without q0's term. The optimum knows the whole path in advance; no method does",
            ["method", "min clearance [mm]", "gap to best [mm]", "min clearance after q0 [mm]",
             "gap after q0 [mm]", "Σ H_v", "Σ H_v / best", "Σ H_v / best, after q0",
             "comparable (on the manifold, on q0's branch, within the step limits)"], rows))
        sensitivity = sensitivity_table(scene, optima[scene], mine)
        if sensitivity is not None:
            blocks.append(sensitivity)
    if len(optima) > 1 and not gaps.empty:
        rows = []
        for label, g in sorted(gaps.groupby("label"), key=lambda kv: kv[0]):
            comparable = g[g.comparable]
            after = comparable.gap_after_q0_m.dropna()
            rows.append([label, str(g.scene.nunique()), str(len(comparable)),
                         f"{np.median(comparable.gap_m) * 1e3:.3g}" if len(comparable) else "–",
                         f"{np.median(after) * 1e3:.3g}" if len(after) else "–",
                         f"{np.median(g.gap_m) * 1e3:.3g}", f"{np.nanmedian(g.h_ratio):.3g}"
                         if g.h_ratio.notna().any() else "–",
                         f"{np.nanmedian(g.h_ratio_after_q0):.3g}" if g.h_ratio_after_q0.notna().any() else "–"])
        blocks.append(Table("Gap to the best achievable over the scenes that have one: per method the scenes, how "
                            "many of its cells are comparable, the median gap over those (over every sample and "
                            "after q0) and over all (flagged ones included), and the median Σ H_v over the best's "
                            "(with and without q0's term)",
                            ["method", "scenes", "comparable cells", "median gap, comparable [mm]",
                             "median gap after q0, comparable [mm]", "median gap, all [mm]", "median Σ H_v / best",
                             "median Σ H_v / best, after q0"], rows))
    return blocks


AT_BEST_M = 1e-4  # a comparable cell within 0.1 mm of the best achievable min clearance is "at the best"


def _above_note(g, clear: dict, after: dict | None) -> str:
    """For a comparable cell above an optimum by more than its bound and the 1 nm a cell may lie off the manifold:
    by how much, said as what it is, the programme's grid missing a trajectory (its bound is a convergence estimate,
    not a proof); '' otherwise."""
    if not g.comparable:
        return ""
    notes = []
    for what, gap, optimum in (("the best", g.gap_m, clear), ("the best after q0", g.gap_after_q0_m, after)):
        if optimum is not None and gap == gap and above_the_best(np.array([gap]), np.array([optimum["bound"]])):
            notes.append(f"{what} by {-gap * 1e3:.3g} mm")
    if not notes:
        return ""
    within = all(-gap <= CLEARANCE_TOLERANCE_M + 1e-12 for gap in (g.gap_m, g.gap_after_q0_m) if gap == gap)
    if within:
        return (f"; ABOVE {' and '.join(notes)}: the programme's grid missed this trajectory (within its "
                f"{CLEARANCE_TOLERANCE_M * 1e3:g} mm convergence tolerance)")
    return f"; ABOVE {' and '.join(notes)}, beyond the programme's convergence tolerance: the optimum is wrong"


def median_mm(gaps: pd.Series) -> str:
    """The median of gaps (m) in mm with its 95 % order-statistic interval; "–" without any."""
    if not len(gaps):
        return "–"
    median, low, high = median_interval(gaps.to_numpy())
    return f"{median * 1e3:.3g} [{low * 1e3:.3g}, {high * 1e3:.3g}]"


def _mm(value: float, digits: int) -> str:
    return "–" if value != value else f"{value * 1e3:.{digits}g}"


def _ratio(value: float) -> str:
    return "–" if value != value else f"{value:.3g}"


def sensitivity_table(scene: str, optima: dict, gaps: pd.DataFrame) -> Table | None:
    """Where the scene's velocity limits are assumed (``redbench best`` stored its optima at fractions of them,
    ``OBJECTIVE@SCALE``): per fraction, the optima and each method's gap after q0; a method faster than the
    fraction allows (its speed limit ratio above it) is not comparable there and is marked. None where there are
    no such optima."""
    columns = sorted({objective_scale(name) for name in optima})
    if columns == [1.0]:
        return None

    def optimum(objective: str, scale: float):
        return optima.get(scaled_objective(objective, scale))

    rows = []
    for objective, what in (("max_min_clearance", "best min clearance [mm]"),
                            ("max_min_clearance_after_q0", "best min clearance after q0 [mm]")):
        rows.append([what, *(_mm(o["value"], 4) if (o := optimum(objective, x)) else "–" for x in columns)])
    crit = [optimum("least_criterion", x) for x in columns]
    rows.append(["best Σ H_v after q0", *(f"{o['value'] - o['h'][0]:.4g}" if o else "–" for o in crit)])
    for g in gaps.groupby("label", sort=True).first().reset_index().itertuples(index=False):
        cells = []
        for x in columns:
            o = optimum("max_min_clearance_after_q0", x)
            if o is None or g.min_clearance_after_q0_m != g.min_clearance_after_q0_m:
                cells.append("–")
                continue
            gap = (o["value"] - g.min_clearance_after_q0_m) * 1e3
            flag = "" if g.on_branch and g.speed_limit_ratio <= x + 1e-9 else " (not comparable)"
            cells.append(f"{gap:.3g}{flag}")
        rows.append([f"{g.label}: gap after q0 [mm]", *cells])
    source = optimum("max_min_clearance", 1.0)["limits_source"]
    return Table(f"Scene {scene}: sensitivity to the assumed velocity limits ({source}): the best achievable at "
                 "fractions of them, and each method's gap after q0 against each; a method whose speed limit ratio is "
                 "above the fraction, or that is off the manifold or q0's branch, is not comparable there (it may pass "
                 "the best)", ["", *(f"{x:g} × the limits" for x in columns)], rows)


def paired_gaps(gaps: pd.DataFrame, reference: str, other: str) -> dict:
    """``reference`` and ``other`` on the instances where both have a gap: the gaps side by side (mm), and how
    often each is at the best (comparable and within ``AT_BEST_M``): both, only one, neither."""
    mine = gaps.groupby(["scene", "label"]).first().reset_index()
    wide = mine.pivot(index="scene", columns="label", values="gap_m")
    comparable = mine.pivot(index="scene", columns="label", values="comparable")
    if reference not in wide or other not in wide:
        return {"pairs": 0}
    both = wide[[reference, other]].dropna(how="any")
    at_best = (comparable.loc[both.index, [reference, other]].astype(bool) & (both <= AT_BEST_M))
    a, b = at_best[reference].to_numpy(), at_best[other].to_numpy()
    return {"pairs": len(both), "reference_mm": both[reference].to_numpy() * 1e3,
            "other_mm": both[other].to_numpy() * 1e3,
            "comparable": comparable.loc[both.index, [reference, other]].astype(bool).all(axis=1).to_numpy(),
            "both": int((a & b).sum()), "reference_only": int((a & ~b).sum()), "other_only": int((~a & b).sum()),
            "neither": int((~a & ~b).sum())}


def _paired_gap_view(family: str, gaps: pd.DataFrame, reference: str, figdir: Path) -> list:
    """The paired view: per other method a table row (instances, at the best: both / only the reference / only the
    other / neither) and a scatter of the reference's gap against the other's per instance."""
    others = sorted(set(gaps.label) - {reference})
    pairs = [(other, paired_gaps(gaps, reference, other)) for other in others]
    pairs = [(other, p) for other, p in pairs if p["pairs"]]
    if not pairs:
        return []
    rows = [[other, str(p["pairs"]), str(p["both"]), str(p["reference_only"]), str(p["other_only"]),
             str(p["neither"])] for other, p in pairs]
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.2 * len(pairs), 4.0), squeeze=False)
    for ax, (other, p) in zip(axes[0], pairs):
        x, y, ok = p["reference_mm"], p["other_mm"], p["comparable"]
        ax.scatter(x[ok], y[ok], s=10, label="both comparable")
        ax.scatter(x[~ok], y[~ok], s=10, facecolors="none", edgecolors="tab:red", label="one flagged")
        limits = [min(0.0, np.min(x), np.min(y)), max(np.max(x), np.max(y), 1e-3)]
        ax.plot(limits, limits, color="grey", linewidth=0.8)
        ax.set_xscale("symlog", linthresh=0.1)
        ax.set_yscale("symlog", linthresh=0.1)
        ax.set_xlabel(f"{reference}: gap [mm]")
        ax.set_ylabel(f"{other}: gap [mm]")
        ax.set_title(f"{p['pairs']} instances", fontsize=9)
        ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"{family}: gap to the best achievable, {reference} against each method per instance "
                 "(above the diagonal: the other is further from the best)", fontsize=9)
    out = figdir / f"family_{family}_best_gap_paired.png"
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return [Table(f"Family {family}: the gap to the best achievable, paired by instance: on the instances where "
                  f"{reference} and the method both ran, how often each is at the best (comparable and within "
                  f"{AT_BEST_M * 1e3:g} mm of it). On one instance the gaps differ exactly as the min clearances do "
                  "(one optimum for both), so their difference is tested in the paired clearance table above",
                  ["method", "instances", "both at the best", f"only {reference}", "only the method", "neither"],
                  rows),
            Figure(out, f"{family}: {reference}'s gap against each method's, one point per instance (symmetric log "
                        "scales; hollow: a flagged cell, off the manifold or over the speed limit)")]


def above_the_best(gap_m: np.ndarray, bound_m: np.ndarray) -> int:
    """The comparable cells whose min clearance exceeds the best achievable by more than the optimum's bound and
    the ``EXACT_TRACKING_M`` a cell may lie off the manifold: ``gap < −bound − 1 nm``. Must be 0 unless the
    optimum is wrong (a check, not a result)."""
    return int((np.asarray(gap_m, float) < -np.asarray(bound_m, float) - EXACT_TRACKING_M).sum())


def family_gap_blocks(family: str, view, cells: pd.DataFrame, figdir: Path, reference: str | None = None) -> list:
    """A family's instances with a stored optimum: per method the comparable instances, the median gap with its
    order-statistic interval, the share within 0.1 mm of the best, and a box plot of the gaps; then the paired
    view against ``reference``."""
    optima = {s: o for s, o in stored_optima(view).items() if family_of(s) == family}
    gaps = cell_gaps(cells, optima, view)
    if gaps.empty:
        return []
    rows, data, labels = [], [], []
    for label, g in sorted(gaps.groupby("label"), key=lambda kv: kv[0]):
        comparable = g[g.comparable]
        within = int((comparable.gap_m <= AT_BEST_M).sum())
        # must be 0, the optimum's own check: a cell on the manifold to EXACT_TRACKING_M may be as far off it, so its
        # clearance may exceed the manifold's optimum by about that (the corrected QP: up to 7e-10 m)
        beyond = above_the_best(comparable.gap_m, comparable.bound_m)
        rows.append([label, str(g.scene.nunique()), str(len(comparable)),
                     median_mm(comparable.gap_m), median_mm(comparable.gap_after_q0_m.dropna()),
                     f"{within}/{len(comparable)}" if len(comparable) else "–",
                     f"{np.median(g.gap_m) * 1e3:.3g}", str(beyond) if len(comparable) else "–"])
        data.append(g.gap_m.to_numpy() * 1e3)
        labels.append(label)
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(data), 4.5))
    ax.boxplot(data, tick_labels=labels, showfliers=True)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_ylabel("best achievable − method's min clearance [mm]")
    ax.set_title(f"{family}: gap to the best achievable over {gaps.scene.nunique()} instances")
    ax.tick_params(axis="x", labelsize=8)
    out = figdir / f"family_{family}_best_gap.png"
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return [Table(f"Family {family}: gap to the best achievable min clearance on the instances with an optimum "
                  "(`redbench best --instances N`); comparable: on the manifold, on q0's branch and within the step "
                  "limits; the "
                  "median gap of the comparable cells with its 95 % order-statistic interval, over every sample and "
                  "after q0 (q0's own clearance, which every method shares, left out: the gap the start cannot pin); "
                  "within 0.1 mm of the "
                  "best; the median gap of all cells (flagged ones included); comparable cells above the best by more "
                  "than its bound and the 1 nm a cell may lie off the manifold (0 unless the optimum is wrong: a "
                  "check, not a result)",
                  ["method", "instances", "comparable", "median gap [mm]", "median gap after q0 [mm]",
                   "within 0.1 mm", "median gap, all [mm]", "above the best"], rows),
            Figure(out, f"{family}: gap to the best achievable min clearance per method (symmetric log scale)"),
            *(_paired_gap_view(family, gaps, reference, figdir) if reference else [])]
