"""Shifted geometric mean, normalised to the best, in the manner of qpbenchmark.

For method m with values v_1…v_n on n problems (lower is better):
``sgm_m = exp(mean_i log(v_i + s)) − s`` with shift s > 0; the reported figure is the ratio
of shifted means ``(sgm_m + s) / (min_m' sgm_m' + s)`` (1.0 = best; defined also where the
best is 0, e.g. a zero tracking error). A problem a method failed counts at the penalty value
(the caller gives it: here 10 × the worst successful value on that problem).
"""

from __future__ import annotations

import numpy as np


def shifted_geometric_mean(values, shift: float) -> float:
    """``exp(mean(log(v + shift))) − shift`` of non-negative values."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return float("nan")
    if np.any(v < 0):
        raise ValueError("shifted geometric mean needs non-negative values")
    return float(np.exp(np.mean(np.log(v + shift))) - shift)


def normalised_sgm(per_method: dict[str, list[float]], shift: float) -> dict[str, float]:
    """Each method's ``(sgm + s) / (best sgm + s)``."""
    sgm = {m: shifted_geometric_mean(v, shift) for m, v in per_method.items()}
    finite = [x for x in sgm.values() if np.isfinite(x)]
    best = min(finite) if finite else float("nan")
    return {m: (x + shift) / (best + shift) for m, x in sgm.items()}
