"""The report's section on scene families (``family_stats`` has the estimands and formulas).

Per family: the rates over its instances (success, collision free, failed, collided) with Wilson intervals and
medians; the
strata (instances where every closest approach is at q0, where no method is clear) and the collision-free
rates within them; the primary paired outcome, completed and collision free, with its two parts (failed,
collided) per method, by McNemar's exact test with the paired difference of rates and the exact conditional
interval that test inverts, and the difference each pair's n detects at 80 % power at Holm's first-step
level; the secondary, clearance, over the instances where both methods finished (a failure is counted once,
in the primary outcome), as wins / ties / losses at the declared practical margin with the sign test and the
effect (W − L)/n on the same scale with the same kind of interval, and the counts at a few margins beside it.
Every p-value of the section is shown raw and Holm-adjusted over all of them, and "significant" is decided by
the adjusted p only. The claims over a family are
estimated rates with their estimands, never verdicts. Box plots of the distributions and of the paired
differences.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from redbench.problem.instance_names import family_of  # noqa: E402
from redbench.reporting.best_gaps import family_gap_blocks  # noqa: E402
from redbench.reporting.certified_gaps import family_certified_blocks  # noqa: E402
from redbench.reporting.document import Figure, Heading, Paragraph, Table  # noqa: E402
from redbench.reporting.family_answers import family_answers_table  # noqa: E402
from redbench.reporting.family_stats import (  # noqa: E402
    ALPHA,
    POWER,
    PairedBinary,
    PairedMetric,
    claim_rates,
    conditional_difference,
    detectable_difference,
    executable_instances,
    holm,
    instance_outcomes,
    paired_binary,
    paired_metric,
    strata,
    wilson,
)
from redbench.reporting.pooled import common_instances, summary_table  # noqa: E402
from redbench.running.export import cell_label  # noqa: E402
from redbench.running.metrics import PRACTICAL_MARGINS  # noqa: E402
from redbench.running.robustness import DIVERGED_DQ, probe_flags  # noqa: E402

# the clearance margins of the sensitivity table (m), beside the declared one
SENSITIVITY_M = (0.0, 1e-4, 1e-3)
DISTRIBUTIONS = (("max_tracking_error_m", "max tracking error [m]", True),
                 ("min_clearance_m", "min clearance [m]", False),
                 ("velocity_fluctuation", "velocity fluctuation [rad/s]", True),
                 ("median_step_s", "median step time [s]", True))


def family_cells(cells: pd.DataFrame) -> pd.DataFrame:
    """The cells of family instances, with a ``family`` column."""
    marked = cells.assign(family=cells.scene.map(family_of))
    return marked[marked.family != marked.scene]


def _mm(value: float) -> str:
    """A length in m shown in mm, 3 significant digits; ±∞ (a failed run's rank) as ±∞."""
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return "–" if math.isnan(value) else f"{value * 1e3:.3g}"


def _p(value: float) -> str:
    return "–" if math.isnan(value) else f"{value:.2g}"


def _pp(value: float) -> str:
    """A difference of rates in percentage points."""
    return "–" if math.isnan(value) else f"{100 * value:+.1f}"


@dataclass
class FamilyComparisons:
    """One family's outcomes, strata and paired comparisons of ``reference`` against every other method."""

    family: str
    cells: pd.DataFrame
    outcomes: pd.DataFrame
    strata: pd.DataFrame
    reference: str
    collision_free: list[PairedBinary]
    clearance: list[PairedMetric]


def compare_family(family: str, cells: pd.DataFrame, margin: float) -> FamilyComparisons:
    outcomes = instance_outcomes(cells)
    labels = sorted(outcomes.label.unique())
    reference = "stepwise" if "stepwise" in labels else labels[0]
    others = [label for label in labels if label != reference]
    binary = [paired_binary(outcomes, reference, other, alpha=None) for other in others]  # power: compared_families
    clearance = [paired_metric(outcomes, reference, other, "clearance", margin, True, SENSITIVITY_M)
                 for other in others]
    return FamilyComparisons(family, cells, outcomes, strata(outcomes), reference,
                             [b for b in binary if b.n], [c for c in clearance if c.pairs])


def compared_families(cells: pd.DataFrame, margins: dict[str, float] | None = None
                      ) -> tuple[list[FamilyComparisons], dict[int, float], float]:
    """Every family of ``cells`` compared (``compare_family``), the Holm-adjusted p of each of their tests (by
    ``id`` of the test) over all of them, and the clearance margin (m) used: ``margins`` over
    ``PRACTICAL_MARGINS``. Each collision-free test's detectable difference is at Holm's first-step level
    α/m, m the number of tests: the most stringent level a decision of the section uses; and every interval
    is simultaneous over the m tests (Bonferroni, level 1 − α/m): one excludes 0 exactly when its raw p is
    below α/m, which puts its Holm-adjusted p below α too, so no interval clears 0 beside a "no difference"."""
    margin = {**PRACTICAL_MARGINS, **(margins or {})}["min_clearance_m"]
    marked = family_cells(cells)
    comparisons = [compare_family(f, g, margin) for f, g in sorted(marked.groupby("family"), key=lambda kv: kv[0])]
    m = sum(len(fc.collision_free) + len(fc.clearance) for fc in comparisons)
    level = 1 - ALPHA / m if m else 1 - ALPHA
    for fc in comparisons:
        fc.collision_free = [replace(b, alpha=ALPHA / m, detectable=detectable_difference(
            b.n, (b.a_only + b.b_only) / b.n if b.n else 0.0, ALPHA / m),
            **dict(zip(("low", "high"), conditional_difference(b.a_only, b.b_only, b.n, level)[1:])))
            for b in fc.collision_free]
        fc.clearance = [replace(c, **dict(zip(("low", "high"), conditional_difference(
            c.counts.wins, c.counts.losses, c.pairs, level)[1:]))) for c in fc.clearance]
    tests = [t for fc in comparisons for t in (*fc.collision_free, *fc.clearance)]
    return comparisons, dict(zip((id(t) for t in tests), holm([t.p for t in tests]))), margin


def _rates_table(fc: FamilyComparisons) -> Table:
    rows = []
    for label, g in sorted(fc.outcomes.groupby("label"), key=lambda kv: kv[0]):
        n = len(g)
        ok_cells = fc.cells[(fc.cells.label == label) & (fc.cells.status == "ok")]
        med = ok_cells[[c for c, *_ in DISTRIBUTIONS]].median()
        rows.append([label, str(n), str(wilson(int(g.ok.sum()), n)), str(wilson(int(g.clear.sum()), n)),
                     str(wilson(int(g.failed.sum()), n)), str(wilson(int(g.collided.sum()), n)),
                     _executable_rate(fc.cells[fc.cells.label == label]),
                     f"{med.max_tracking_error_m * 1e3:.3g}", f"{med.min_clearance_m * 1e3:.3g}",
                     f"{med.velocity_fluctuation:.3g}", f"{med.median_step_s * 1e6:.3g}"])
    counts = fc.outcomes.groupby("label").scene.nunique()
    differ = ("" if counts.nunique() == 1 else " The methods ran on different instance sets (" + ", ".join(
        f"{label}: {n}" for label, n in counts.items()) + "): compare their rates within one set; the paired "
        "tables below compare them on the instances both ran.")
    repeats = int(fc.outcomes.repeats.max())
    over = f" (each instance over its {repeats} repeats: ok and clear only if every repeat is)" if repeats > 1 else ""
    return Table(f"Family {fc.family}: rates over its instances{over} with 95 % Wilson intervals; completed and "
                 "collision free, and its two parts: failed (did not finish) and collided (finished with a sample in "
                 "contact), which add up to the rest; a failed run is neither a success nor executable; executable "
                 "as timed: within the robot's "
                 "published joint velocity, acceleration (and jerk) limits at the scene's timing; medians over the "
                 "cells that finished ok." + differ,
                 ["method", "instances", "success", "completed and collision free", "failed", "collided",
                  "executable as timed", "max error [mm]",
                  "min clearance [mm]", "velocity fluctuation [rad/s]", "median step [µs]"], rows)


def _executable_rate(cells: pd.DataFrame) -> str:
    """The share of instances whose every repeat is executable as timed within the robot's published limits
    (a failed run is not), with its Wilson interval; "not available" where the robot has no velocity and
    acceleration limits."""
    if "executable_as_timed" not in cells or cells.executable_as_timed.isna().all():
        return "not available (no published limits)"
    yes = executable_instances(cells)
    return str(wilson(int(yes.sum()), len(yes)))


def _strata_blocks(fc: FamilyComparisons) -> list:
    s = fc.strata
    n = len(s)
    informative = set(s.index[s.informative])
    text = (f"Strata of {fc.family}'s {n} instances: on {int(s.q0_bound.sum())} every method's closest approach is "
            f"at q0 (nothing a method does changes its clearance), on {int(s.none_clear.sum())} no method is "
            f"collision free, {len(informative)} are neither (informative). A method's criterion engages where "
            "its d_min comes within λ at some sample (H_v positive at a sample; a failed run counts as engaged); "
            "elsewhere it never acts on the obstacles.")
    rows = []
    for label, g in sorted(fc.outcomes.groupby("label"), key=lambda kv: kv[0]):
        engaged = g[g.engaged]
        inf = g[g.scene.isin(informative)]
        rows.append([label, str(wilson(int(g.clear.sum()), len(g))),
                     f"{len(engaged)}", str(wilson(int(engaged.clear.sum()), len(engaged))),
                     str(wilson(int(inf.clear.sum()), len(inf)))])
    table = Table(f"Family {fc.family}: collision-free rates by stratum (95 % Wilson intervals): over every instance, "
                  "over the instances where the method's own criterion engaged, over the informative instances",
                  ["method", "all instances", "criterion engaged on", "where engaged", "informative instances"], rows)
    return [Paragraph(text), table]


def _binary_table(fc: FamilyComparisons, adjusted: dict) -> Table:
    rows = [[f"{b.a} vs {b.b}", str(b.n), str(b.both), str(b.a_only), str(b.b_only), str(b.neither),
             f"{b.a_failed} / {b.a_collided}", f"{b.b_failed} / {b.b_collided}",
             f"{_pp(b.difference)} [{_pp(b.low)}, {_pp(b.high)}]", _p(b.p), _p(adjusted[id(b)]),
             "none at this discordance" if math.isnan(b.detectable) else f"{100 * b.detectable:.1f}"]
            for b in fc.collision_free]
    alpha = fc.collision_free[0].alpha if fc.collision_free else ALPHA
    return Table(f"Family {fc.family}, primary outcome: completed and collision free, paired on the same instances. "
                 "Both / only first / only second / neither clear; each method's not-clear instances split into "
                 "failed / collided; the difference of the two rates (first − second, percentage points) with the "
                 "exact conditional interval McNemar's test inverts (Clopper–Pearson on the discordant pairs, times "
                 f"their share), simultaneous over the section's tests (level 1 − α/m = {1 - alpha:.4g}: it excludes 0 "
                 "exactly when McNemar's raw p < α/m, and then the Holm p is below 0.05); McNemar's exact p, raw and "
                 "Holm-adjusted over every test of this section; the difference this pair's n detects with "
                 f"{POWER * 100:.0f} % power at Holm's first-step level α/m = {alpha:.2g} (exact test) given the "
                 "observed discordant share",
                 ["pair", "instances", "both", "only first", "only second", "neither", "first failed / collided",
                  "second failed / collided", "difference [pp]", "McNemar p", "Holm p",
                  f"detectable at {POWER * 100:.0f} % [pp]"], rows)


def _clearance_table(fc: FamilyComparisons, adjusted: dict, margin: float) -> Table:
    rows = [[f"{c.a} vs {c.b}", str(c.pairs), str(c.left_out), str(c.counts), _p(c.p), _p(adjusted[id(c)]),
             f"{_pp(c.effect)} [{_pp(c.low)}, {_pp(c.high)}]"] for c in fc.clearance]
    return Table(f"Family {fc.family}, secondary outcome: min clearance, paired (first − second) on the instances "
                 "where both finished (an instance with a failed run is left out here: it is counted once, in the "
                 f"primary outcome). Wins / ties / losses of the first at the practical margin of {margin * 1e3:g} "
                 "mm (a smaller difference is a tie); the sign test on wins against losses, raw and Holm-adjusted; "
                 "the effect on the same scale, (wins − losses) / instances in percentage points, with the exact "
                 "conditional interval the sign test inverts, simultaneous over the section's tests as in the "
                 "primary table (it excludes 0 only on differences at least the margin wide, and then the Holm p is "
                 "below 0.05)",
                 ["pair", "both finished", "left out (a failed run)", "wins / ties / losses", "sign test p",
                  "Holm p", "(wins − losses) / n [pp]"], rows)


def _sensitivity_table(fc: FamilyComparisons) -> Table:
    rows = [[f"{c.a} vs {c.b}", *(str(c.sensitivity[m]) for m in SENSITIVITY_M)] for c in fc.clearance]
    return Table(f"Family {fc.family}: min clearance wins / ties / losses of the first method at other margins, so a "
                 "direction that a margin decides is seen",
                 ["pair", *(f"margin {m * 1e3:g} mm" for m in SENSITIVITY_M)], rows)


def knife_edge_scenes(cells: pd.DataFrame, labels: tuple[str, ...], diverged_too: bool = False) -> set[str]:
    """The instances on which any repeat of any of ``labels`` is knife-edge (its perturbation probe flipped an
    outcome: ``running.robustness``), and with ``diverged_too`` also those whose probe diverged (not robust)."""
    if "knife_edge" not in cells:
        return set()
    chosen = cells[cells.label.isin(labels)]
    knife, moved = probe_flags(chosen.knife_edge, chosen.get("probe_max_dq", pd.Series(np.nan, index=chosen.index)))
    return set(chosen[knife | (moved if diverged_too else False)].scene)


def _knife_edge_table(fc: FamilyComparisons, adjusted: dict) -> Table | None:
    """Per method, its knife-edge instances; per paired collision-free test, the test again without the
    instances knife-edge for either method, and whether its verdict (Holm p < 0.05) survives that."""
    if "knife_edge" not in fc.cells or fc.cells.knife_edge.isna().all():
        return None
    rows = []
    for label, g in sorted(fc.cells.groupby("label"), key=lambda kv: kv[0]):
        knife = len(knife_edge_scenes(g, (label,)))
        rows.append([label, f"{knife} knife-edge, {len(knife_edge_scenes(g, (label,), True)) - knife} diverged of "
                            f"{g.scene.nunique()}", "", "", "", ""])
    for b in fc.collision_free:
        dropped = knife_edge_scenes(fc.cells, (b.a, b.b), diverged_too=True)
        kept = paired_binary(fc.outcomes[~fc.outcomes.scene.isin(dropped)], b.a, b.b)
        before = adjusted[id(b)] < 0.05
        # the same Holm step as the full test had: its adjusted p over its raw p, applied to the kept test's p
        factor = adjusted[id(b)] / b.p if b.p > 0 else 1.0
        after = min(1.0, kept.p * factor) < 0.05 and (kept.difference > 0) == (b.difference > 0)
        verdict = ("no verdict to keep" if not before else "survives" if after else "does NOT survive")
        rows.append([f"{b.a} vs {b.b}", f"{b.n - kept.n} of {b.n} dropped",
                     f"{_pp(kept.difference)} [{_pp(kept.low)}, {_pp(kept.high)}]", _p(kept.p),
                     _p(min(1.0, kept.p * factor)), verdict])
    return Table(f"Family {fc.family}: per method, its knife-edge instances (the cell's perturbation probe, q0 and "
                 "every obstacle moved by 1e-9, flipped its status, collision count or executability) and its "
                 f"diverged ones (no outcome flipped, but the probe's trajectory moved by more than {DIVERGED_DQ:g}: "
                 "another way); per pair, each collision-free test again on the robust instances only (neither "
                 "knife-edge nor diverged for either method), with the Holm step of the full test, and whether its "
                 "verdict survives",
                 ["method or pair", "not robust instances", "difference without them [pp]", "McNemar p", "Holm p",
                  "verdict"], rows)


def _power_paragraph(fc: FamilyComparisons, adjusted: dict) -> Paragraph:
    parts = []
    alpha = fc.collision_free[0].alpha if fc.collision_free else ALPHA
    for b in fc.collision_free:
        share = (b.a_only + b.b_only) / b.n if b.n else 0.0
        detect = "no difference" if math.isnan(b.detectable) else f"{100 * b.detectable:.1f} pp"
        verdict = "significant" if adjusted[id(b)] < ALPHA else "not significant"
        parts.append(f"{b.b} (n = {b.n}): {100 * share:.0f} % discordant, 80 % power at {detect}, observed "
                     f"{_pp(b.difference)} pp ({verdict} after Holm)")
    return Paragraph(f"Power on {fc.family}: for each pair, on its own instances, the difference in collision-free "
                     f"rate between {fc.reference} and the other method at which McNemar's exact test has "
                     f"{POWER * 100:.0f} % power at Holm's first-step level α/m = {alpha:.2g}, at the observed share "
                     "of discordant instances. " + "; ".join(parts)
                     + ". The figure is the difference the test would detect four times in five at that level; a "
                     "smaller difference is detected less often, not ruled out.")


def distributions_figure(family: str, cells: pd.DataFrame, out: Path) -> Path | None:
    """Box plots over the instances, one box per method, of the main metrics."""
    ok = cells[cells.status == "ok"]
    if ok.empty:
        return None
    labels = sorted(ok.label.unique())
    fig, axes = plt.subplots(1, len(DISTRIBUTIONS), figsize=(4.2 * len(DISTRIBUTIONS), 4.5))
    for ax, (column, title, log) in zip(axes, DISTRIBUTIONS):
        data = [ok[ok.label == label][column].to_numpy(float) for label in labels]
        if log:
            data = [np.maximum(d, 1e-18) for d in data]
            ax.set_yscale("log")
        ax.boxplot(data, tick_labels=[label.replace(" ", "\n", 1) for label in labels], showfliers=True)
        ax.set_title(title)
        ax.tick_params(axis="x", labelrotation=60, labelsize=7)
    fig.suptitle(f"{family}: distributions over {ok.scene.nunique()} instances")
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def paired_differences_figure(fc: FamilyComparisons, margin: float, out: Path) -> Path | None:
    """The paired clearance differences (reference − other, mm) per method over the instances both finished,
    symmetric-log scale linear within the margin, the margin drawn; the instances left out for a failed run
    counted in the label."""
    if not fc.clearance:
        return None
    fig, ax = plt.subplots(figsize=(1.8 + 1.6 * len(fc.clearance), 4.5))
    data, labels = [], []
    for c in fc.clearance:
        data.append(c.differences * 1e3)
        labels.append(c.b + (f"\n({c.left_out} left out: a failed run)" if c.left_out else ""))
    ax.boxplot(data, tick_labels=labels, showfliers=True)
    ax.set_yscale("symlog", linthresh=max(margin * 1e3, 1e-3))
    for sign in (-1, 1):
        ax.axhline(sign * margin * 1e3, color="grey", linestyle="--", linewidth=0.8)
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.set_ylabel(f"{fc.reference} − other, min clearance [mm]")
    ax.set_title(f"{fc.family}: paired clearance differences (dashed: ±{margin * 1e3:g} mm margin)")
    ax.tick_params(axis="x", labelsize=8)
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def _claims_table(comparisons: list[FamilyComparisons]) -> Table | None:
    rows = []
    for fc in comparisons:
        for claim in claim_rates(fc.cells):
            rows.append([fc.family, claim.number, claim.estimand, str(claim.rate), claim.note])
    if not rows:
        return None
    return Table("The paper's per-scene claims 1 and 2 over each family, as estimated rates (95 % Wilson intervals; a "
                 "failed run counts against them): each says how often the claim holds on the family's distribution of "
                 "scenes and over which instances, not whether it holds (the verdicts on the paper's own scenes are in "
                 "the claims table above)", ["family", "#", "estimand", "rate", "note"], rows)


def verdict_of(test, adjusted_p: float) -> str:
    """A paired test's verdict in words, decided by its Holm-adjusted p only."""
    if isinstance(test, PairedBinary):
        if adjusted_p < ALPHA and test.difference:
            return f"{test.a if test.difference > 0 else test.b} completes clear more often"
        return "no difference shown"
    if test.counts.wins + test.counts.losses == 0:
        return "a tie (every difference under the margin)"
    if adjusted_p < ALPHA and test.counts.wins != test.counts.losses:
        return f"{test.a if test.counts.wins > test.counts.losses else test.b} keeps more clearance"
    return "no difference shown"


def _tests_by_pair(comparisons: list[FamilyComparisons], adjusted: dict) -> dict:
    """(family, outcome, pair) → (verdict, n, Holm p) of every test."""
    out = {}
    for fc in comparisons:
        for outcome, tests in (("completed and collision free", fc.collision_free), ("min clearance", fc.clearance)):
            for test in tests:
                n = test.n if isinstance(test, PairedBinary) else test.pairs
                out[(fc.family, outcome, f"{test.a} vs {test.b}")] = (verdict_of(test, adjusted[id(test)]), n,
                                                                      adjusted[id(test)])
    return out


def confirmatory_blocks(view, comparisons: list[FamilyComparisons], adjusted: dict) -> list:
    """For a confirmatory run (its matrix's ``confirms`` names the exploratory matrix): what the design is, and
    each of its verdicts beside the exploratory run's on the same family, outcome and pair, read from the
    exploratory store beside this one (``results/<confirms>``, or its committed ``cells.csv`` where the store is
    not there, at the default margins); empty for an exploratory run."""
    from redbench.errors import RedbenchError
    from redbench.reporting.results_view import ResultsView

    confirms = view.run["environment"].get("confirms") if view is not None else None
    if not confirms:
        return []
    mine = _tests_by_pair(comparisons, adjusted)
    ranges = ", ".join(f"{fc.family} {len(fc.strata)} instances ({_index_range(fc.outcomes.scene)})"
                       for fc in comparisons)
    blocks: list = [Heading("Confirmatory run"), Paragraph(
        f"This run is confirmatory: its families, pairs, outcomes and n per family were declared in its matrix "
        f"before it ran, on fresh instances the exploratory run `{confirms}` never used ({ranges}). Its "
        f"{len(mine)} tests are Holm-adjusted among themselves; its verdicts are the ones to quote, the exploratory "
        "run's are printed beside them only to show which held up.")]
    exploratory_dir = view.directory.parent / confirms
    try:
        other = ResultsView(exploratory_dir)
    except RedbenchError as exc:
        export = exploratory_dir / "cells.csv"  # a clone has the committed export, not the store
        if not export.is_file():
            blocks.append(Paragraph(f"The exploratory store is not beside this one ({exc}): no side-by-side table."))
            return blocks
        theirs_cells = pd.read_csv(export, dtype={"message": str, "params": str})
        theirs_cells["label"] = [cell_label(m, p) for m, p in zip(theirs_cells.method, theirs_cells.params)]
        theirs_comparisons, theirs_adjusted, _ = compared_families(theirs_cells)
    else:
        try:
            theirs_comparisons, theirs_adjusted, _ = compared_families(other.cells,
                                                                       other.run["environment"].get("margins"))
        finally:
            other.close()
    theirs = _tests_by_pair(theirs_comparisons, theirs_adjusted)
    rows = []
    for key, (verdict, n, p) in sorted(mine.items()):
        before = theirs.get(key)
        rows.append([*key, f"{before[0]} (n = {before[1]}, Holm p {_p(before[2])})" if before else "not tested",
                     f"{verdict} (n = {n}, Holm p {_p(p)})",
                     "–" if before is None else "yes" if before[0] == verdict else "no"])
    blocks.append(Table(f"Confirmatory verdicts beside the exploratory run's (`{confirms}`), per family, outcome and "
                        "pair: each verdict decided by its own run's Holm-adjusted p",
                        ["family", "outcome", "pair", "exploratory", "confirmatory", "same verdict"], rows))
    return blocks


def _index_range(scenes: pd.Series) -> str:
    from redbench.problem.instance_names import split_instance_name

    indices = sorted({split_instance_name(s)[1] for s in scenes})
    return f"#{indices[0]}–#{indices[-1]}" if indices else "none"


@dataclass
class FamilySection:
    """The family section in two parts: ``summary`` (the answers, the design, the claims over the families and,
    per family, its rates, its pooled summary over the instances every method ran and its paired tests: one
    screen each) and ``appendix`` (per family its strata, power, knife-edge, sensitivity and gap tables and the
    figures)."""

    summary: list
    appendix: list
    answers: Table | None


def family_section(cells: pd.DataFrame, figdir: Path, summaries: dict | None = None,
                   margins: dict[str, float] | None = None, view=None) -> FamilySection:
    """The report blocks for every family in ``cells`` (empty parts if there is none); ``margins`` the run's
    practical margins (default ``PRACTICAL_MARGINS``); ``view`` the store, for the optima ``redbench best``
    stored (each family's gap to the best achievable)."""
    comparisons, adjusted, margin = compared_families(cells, margins)
    if not comparisons:
        return FamilySection([], [], None)
    tests = len(adjusted)
    blocks: list = [Heading("Scene families")]
    blocks.append(Paragraph(
        "Each family's instances are drawn from its file (`robots/families/`), instance i a deterministic function "
        "of the file, its seed and i (`redbench show FAMILY#i`); invalid draws are rejected and redrawn."
        + "".join(f" {f}: {s.rejected} of {s.rejected + s.instances} draws rejected."
                  for f, s in (summaries or {}).items())
        + " Comparisons pair the methods on the same instances. The primary outcome is completed and collision free "
        "(McNemar), printed with its two parts (failed, collided); min clearance is secondary, compared where both "
        f"methods finished, with a practical margin of {margin * 1e3:g} mm (a smaller difference is a tie). "
        "Max tracking error is not tested: the stepwise method tracks exactly by construction (claim 1), so every "
        f"such test is won. The section prints {tests} tests; every p-value is shown raw and Holm-adjusted over "
        "all of them, and a difference is called significant only by its Holm-adjusted p."))
    blocks.extend(confirmatory_blocks(view, comparisons, adjusted))
    claims = _claims_table(comparisons)
    if claims:
        blocks.append(claims)
    appendix: list = [Heading("Scene families: every table")]
    for fc in comparisons:
        blocks.append(Heading(f"Family {fc.family}", 3))
        blocks.append(_rates_table(fc))
        common = common_instances(fc.cells)
        blocks.append(summary_table(fc.cells, common, what="instances"))
        if fc.collision_free:
            blocks.append(_binary_table(fc, adjusted))
        if fc.clearance:
            blocks.append(_clearance_table(fc, adjusted, margin))
        appendix.append(Heading(f"Family {fc.family}", 3))
        appendix.extend(_strata_blocks(fc))
        if fc.collision_free:
            appendix.append(_power_paragraph(fc, adjusted))
        knife = _knife_edge_table(fc, adjusted)
        if knife is not None:
            appendix.append(knife)
        if fc.clearance:
            appendix.append(_sensitivity_table(fc))
        figure = distributions_figure(fc.family, fc.cells, figdir / f"family_{fc.family}.png")
        if figure:
            appendix.append(Figure(figure, f"{fc.family}: max tracking error, min clearance, velocity fluctuation and "
                                           "per-step time over the instances"))
        if view is not None:
            appendix.extend(family_gap_blocks(fc.family, view, fc.cells, figdir, fc.reference))
            appendix.extend(family_certified_blocks(fc.family, view, fc.cells))
        figure = paired_differences_figure(fc, margin, figdir / f"family_{fc.family}_paired.png")
        if figure:
            appendix.append(Figure(figure, f"{fc.family}: paired min-clearance differences, {fc.reference} − each "
                                           "method"))
    return FamilySection(blocks, appendix, family_answers_table(comparisons, adjusted, margin, ALPHA))
