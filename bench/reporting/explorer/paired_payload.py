"""The report's paired comparisons of each family, as the explorer's families view shows them.

The numbers are the report's own (``family_report.compared_families``): per family, its reference method
(stepwise where it ran) against every other, on the instances both ran.

* **completed and collision free** (primary): both / only the reference / only the other / neither clear, each
  method's failed and collided instances, the difference of rates (reference − other) with the exact
  conditional 95 % interval McNemar's test inverts, McNemar's exact p, raw and Holm-adjusted, and the difference
  the pair's n detects at 80 % power at Holm's first-step level;
* **min clearance** (secondary), over the instances where both finished: wins / ties / losses of the
  reference at the practical margin (a smaller difference is a tie), how many instances were left out for a
  failed run (counted once, in the primary), the sign test's p raw and Holm-adjusted, and the effect
  (wins − losses) / n with the exact conditional interval the sign test inverts.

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
                 "neither": b.neither, "a_failed": b.a_failed, "a_collided": b.a_collided, "b_failed": b.b_failed,
                 "b_collided": b.b_collided, "difference": _value(b.difference), "low": _value(b.low),
                 "high": _value(b.high), "p": _value(b.p), "holm": _value(adjusted[id(b)]),
                 "detectable": _value(b.detectable), "alpha": b.alpha} for b in fc.collision_free],
            "clearance": [
                {"a": c.a, "b": c.b, "pairs": c.pairs, "left_out": c.left_out, "wins": c.counts.wins,
                 "ties": c.counts.ties, "losses": c.counts.losses, "p": _value(c.p), "holm": _value(adjusted[id(c)]),
                 "effect": _value(c.effect), "low": _value(c.low), "high": _value(c.high)} for c in fc.clearance],
        }
    return {"families": families, "tests": len(adjusted), "margin_m": margin}
