"""Statistics over the instances of a scene family: rates with intervals, paired comparisons, and the
paper's per-scene claims judged over a family.

* a rate k/n with its 95 % **Wilson score interval** (``scipy.stats.binomtest(k, n).proportion_ci(
  method="wilson")``): ``(p̂ + z²/2n ± z sqrt(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)``;
* a **paired comparison** of method A against B on the instances where both finished ok: A's win rate
  (ties left out) with its Wilson interval and the two-sided **sign test**'s p-value (``binomtest(wins,
  wins + losses, 0.5)``), and the **median of the paired differences** A − B with a 95 % percentile
  bootstrap interval (``scipy.stats.bootstrap``, 2000 resamples, a fixed seed: the same figures on every
  run);
* the claims a single instance can show: claim 1 (stepwise tracking exact: max error ≤ 1e-12 m) and
  claim 2 (stepwise clear: min clearance > 0 and no sample in contact), as rates over the instances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0
EXACT_TRACKING_M = 1e-12


@dataclass(frozen=True)
class Rate:
    """k of n, with the Wilson score interval at ``CONFIDENCE``."""

    k: int
    n: int
    low: float
    high: float

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else float("nan")

    def __str__(self) -> str:
        if not self.n:
            return "–"
        return f"{100 * self.value:.1f} % [{100 * self.low:.1f}, {100 * self.high:.1f}] ({self.k}/{self.n})"


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> Rate:
    """The rate k/n with its Wilson score interval (scipy's ``binomtest(...).proportion_ci``)."""
    if n == 0:
        return Rate(0, 0, float("nan"), float("nan"))
    interval = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return Rate(int(k), int(n), float(interval.low), float(interval.high))


@dataclass(frozen=True)
class Paired:
    """Method ``a`` against ``b`` on ``metric`` over the instances where both finished ok."""

    a: str
    b: str
    metric: str
    higher_is_better: bool
    pairs: int
    wins: Rate  # a better than b, ties left out
    sign_p: float
    median_difference: float  # a − b
    low: float
    high: float


def sign_test(wins: int, losses: int) -> float:
    """Two-sided sign test p-value of ``wins`` against ``losses`` (ties dropped before)."""
    n = wins + losses
    return float(stats.binomtest(wins, n, 0.5).pvalue) if n else float("nan")


def median_interval(differences: np.ndarray) -> tuple[float, float]:
    """The 95 % percentile bootstrap interval of the median of ``differences``."""
    if len(differences) < 2 or np.all(differences == differences[0]):
        value = float(np.median(differences)) if len(differences) else float("nan")
        return value, value
    result = stats.bootstrap((differences,), np.median, confidence_level=CONFIDENCE, n_resamples=BOOTSTRAP_RESAMPLES,
                             method="percentile", rng=np.random.default_rng(BOOTSTRAP_SEED), vectorized=True)
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def paired(cells: pd.DataFrame, a: str, b: str, metric: str, higher_is_better: bool) -> Paired:
    """A paired comparison of labels ``a`` and ``b`` on ``metric`` (one row per instance and label)."""
    ok = cells[cells.status == "ok"]
    wide = ok.pivot_table(index="scene", columns="label", values=metric, aggfunc="median")
    both = wide[[a, b]].dropna() if a in wide and b in wide else pd.DataFrame(columns=[a, b])
    diff = (both[a] - both[b]).to_numpy(float)
    better = diff > 0 if higher_is_better else diff < 0
    worse = diff < 0 if higher_is_better else diff > 0
    wins, losses = int(better.sum()), int(worse.sum())
    low, high = median_interval(diff)
    return Paired(a, b, metric, higher_is_better, len(diff), wilson(wins, wins + losses), sign_test(wins, losses),
                  float(np.median(diff)) if len(diff) else float("nan"), low, high)


def claim_rates(cells: pd.DataFrame, label: str = "stepwise") -> dict[str, Rate]:
    """Claims 1 and 2 over the instances (a failed cell counts against both)."""
    mine = cells[cells.label == label]
    ok = mine[mine.status == "ok"]
    n = mine.scene.nunique()
    exact = int((ok.max_tracking_error_m <= EXACT_TRACKING_M).sum())
    clear = int(((ok.min_clearance_m > 0) & (ok.collisions == 0)).sum())
    return {"1": wilson(exact, n), "2": wilson(clear, n)}
