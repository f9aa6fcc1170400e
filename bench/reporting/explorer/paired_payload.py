"""The report's paired comparisons of each family, as the explorer's families view shows them.

The numbers are the report's own (``family_report.compared_families``): per family, its reference method
(stepwise where it ran) against every other, on the instances both ran.

* **collision free** (primary): both / only the reference / only the other / neither clear (a failed run is
  not clear), the difference of rates (reference − other) with Newcombe's 95 % interval, McNemar's exact p,
  raw and Holm-adjusted, and the difference the family's n detects at 80 % power;
* **min clearance** (secondary): wins / ties / losses of the reference at the practical margin (a smaller
  difference is a tie; a failed run ranks below every clearance, two failed runs tie), how many pairs hold a
  failed run, the sign test's p raw and Holm-adjusted, and the median difference with its order-statistic
  95 % interval (m; ±∞ where the failed runs decide it).

Holm's adjustment runs over every test of every family in the store, as the report's does, so the explorer
and the report print the same adjusted p. Non-finite numbers go to the page as strings ("inf", "-inf",
"nan"): a JSON number cannot hold them.
"""

from __future__ import annotations

import math

import pandas as pd

from redbench.reporting.family_report import compared_families


def _value(x: float) -> float | str:
    """A finite number as itself; ±∞ and NaN by name."""
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def paired_payload(cells: pd.DataFrame, margins: dict[str, float] | None = None) -> dict:
    """Per family: ``reference``, ``instances``, ``collision_free`` and ``clearance`` rows (module docstring);
    and ``tests`` (how many p-values Holm adjusted over) and ``margin_m``."""
    comparisons, adjusted, margin = compared_families(cells, margins)
    families = {}
    for fc in comparisons:
        families[fc.family] = {
            "reference": fc.reference,
            "instances": int(len(fc.strata)),
            "collision_free": [
                {"a": b.a, "b": b.b, "n": b.n, "both": b.both, "a_only": b.a_only, "b_only": b.b_only,
                 "neither": b.neither, "difference": _value(b.difference), "low": _value(b.low),
                 "high": _value(b.high), "p": _value(b.p), "holm": _value(adjusted[id(b)]),
                 "detectable": _value(b.detectable)} for b in fc.collision_free],
            "clearance": [
                {"a": c.a, "b": c.b, "pairs": c.pairs, "with_failure": c.with_failure, "wins": c.counts.wins,
                 "ties": c.counts.ties, "losses": c.counts.losses, "p": _value(c.p), "holm": _value(adjusted[id(c)]),
                 "median": _value(c.median), "low": _value(c.low), "high": _value(c.high)} for c in fc.clearance],
        }
    return {"families": families, "tests": len(adjusted), "margin_m": margin}
