"""The families' lines of "What this run shows": per family, over the instances every one of its methods ran
(``pooled.common_instances``: a family's instances are exchangeable draws, so their intersection is a
smaller sample of the same question), which method leads on each outcome, with ties named as ties.

- Completed and collision free: each method's rate (k/n) over those instances, the leader(s) named (equal
  rates tie), and the section's paired verdicts (McNemar, Holm over every test of the section; each pair on the
  instances both ran), in words.
- Clearance: the section's paired verdicts at the declared practical margin (sign test, Holm).
- Tracking, smoothness, joint travel, step cost: per method, the median over the instances every method
  finished ok (so each median is over the same instances), the leader(s) with every method within the
  column's practical margin (``comparable.TIE_MARGINS``) or equal as printed (``answers.leaders``).
- Executable as timed: each method's rate over the common instances; the leader(s) (equal rates tie).
"""

from __future__ import annotations

from redbench.reporting.answers import MAX_NAMED, OUTCOMES, leaders
from redbench.reporting.document import Table
from redbench.reporting.family_stats import PairedBinary, PairedMetric, executable_instances, instance_outcomes
from redbench.reporting.pooled import common_instances

_CONTINUOUS = [o for o in OUTCOMES if o[1] != "min_clearance_m"]  # clearance is answered by its paired tests


def _named(labels: list[str]) -> str:
    return ", ".join(labels) if len(labels) <= MAX_NAMED else f"{len(labels)} methods"


def _rate_leaders(rates: dict[str, tuple[int, int]], what: str) -> str:
    """The labels with the highest k/n (ties: the same k over the same n), with the rate and the runner-up."""
    if not rates:
        return "–"
    shares = {label: k / n for label, (k, n) in rates.items() if n}
    best = max(shares.values())
    leaders = sorted(label for label, s in shares.items() if s == best)
    n = next(iter(rates.values()))[1]
    if len(leaders) == len(shares) and len(shares) > 1:
        return f"all {len(shares)} tie ({100 * best:.0f} % {what})"
    rest = sorted(((s, label) for label, s in shares.items() if label not in leaders), reverse=True)
    after = f"; next {rest[0][1]} {100 * rest[0][0]:.0f} %" if rest else ""
    return f"{_named(leaders)} ({100 * best:.0f} % of {n} {what}{after})"


def _binary_verdict(test: PairedBinary, adjusted_p: float, alpha: float) -> str:
    if adjusted_p < alpha and test.difference:
        better, worse = (test.a, test.b) if test.difference > 0 else (test.b, test.a)
        return f"{better} > {worse} ({abs(100 * test.difference):.1f} pp, n {test.n}, Holm p {adjusted_p:.2g})"
    return f"{test.a} ~ {test.b} (no difference shown, n {test.n})"


def _metric_verdict(test: PairedMetric, adjusted_p: float, alpha: float) -> str:
    c = test.counts
    if c.wins + c.losses == 0:
        return f"{test.a} ~ {test.b} (a tie: every difference under the margin, n {test.pairs})"
    if adjusted_p < alpha and c.wins != c.losses:
        better, worse = (test.a, test.b) if c.wins > c.losses else (test.b, test.a)
        return f"{better} > {worse} ({test.a} wins / ties / loses {c}, Holm p {adjusted_p:.2g})"
    return f"{test.a} ~ {test.b} (no difference shown; {test.a} wins / ties / loses {c})"


def family_answers_table(comparisons: list, adjusted: dict, margin: float, alpha: float) -> Table:
    """One row per family (``family_report.FamilyComparisons``): the instances compared, the leaders of each
    outcome and the paired verdicts (``adjusted``: Holm-adjusted p by ``id`` of the test)."""
    rows = []
    for fc in comparisons:
        common = common_instances(fc.cells)
        cells = fc.cells[fc.cells.scene.isin(common)]
        outcomes = instance_outcomes(cells)
        labels = sorted(outcomes.label.unique())
        n = len(common)
        clear = {label: (int(g.clear.sum()), len(g)) for label, g in outcomes.groupby("label")}
        finished = outcomes.groupby("scene").ok.all()
        both = set(finished.index[finished])
        medians = cells[cells.scene.isin(both) & (cells.status == "ok")]
        per_instance = medians.groupby(["label", "scene"], as_index=False).median(numeric_only=True)
        continuous = [leaders(per_instance, col, scale, lower, unit) if len(both) else "– (no instance where "
                      "every method finished)" for _, col, scale, lower, unit in _CONTINUOUS]
        if "executable_as_timed" in cells and cells.executable_as_timed.notna().any():
            per = executable_instances(cells).groupby(level="label")
            executable = _rate_leaders({label: (int(g.sum()), len(g)) for label, g in per}, "instances")
        else:
            executable = "not available (no published limits)"
        rows.append([fc.family, f"{n} instances × {len(labels)} methods; {len(both)} where every method finished",
                     _rate_leaders(clear, "instances"),
                     "; ".join(_binary_verdict(b, adjusted[id(b)], alpha) for b in fc.collision_free) or "–",
                     "; ".join(_metric_verdict(c, adjusted[id(c)], alpha) for c in fc.clearance) or "–",
                     *continuous, executable])
    return Table("What this run shows, per family: over the instances every one of its methods ran, the method(s) "
                 "with the highest completed-and-collision-free rate, the paired verdicts of the family section (> : "
                 "significantly better after Holm over every test of the section; ~ : no difference shown, which is "
                 "not a proof of none), each pair on the instances both ran; clearance paired at the practical margin "
                 f"of {margin * 1e3:g} mm; tracking, smoothness, joint travel and step cost as medians over the "
                 "instances every method finished, leaders with every method within the column's practical margin "
                 "(0.1 mm of max error; elsewhere the same value to three digits); executable as timed within every "
                 "published joint limit. The family tables below hold every number",
                 ["family", "compared on", "completed and collision free", "collision free, paired",
                  "min clearance, paired", *(o[0] for o in _CONTINUOUS), "executable as timed"], rows)

