"""Statistics over the instances of a scene family: per-instance outcomes, strata, rates with intervals,
paired comparisons with practical margins, multiplicity control and power.

**Outcomes per instance and method** (``instance_outcomes``; a family matrix may repeat a cell): *ok* if
every repeat finished ok; *clear* if ok and every repeat kept ``min_clearance_m > 0`` with no sample in
contact; a run that is not clear either *failed* (did not finish) or *collided* (finished in contact), the
two parts printed beside the rate; *clearance* the median over the repeats (compared only where both
methods finished: a failure is counted once, in the primary outcome); *engaged* if the criterion acted at
some sample (``max_H > 0``: d_min came within λ), and a failed cell counts as engaged (it stays in the
denominator of a rate over the engaged instances); *at q0* if the closest approach is q0's
(``min_clearance_m ≥ initial_clearance_m``).

**Strata per instance** (``strata``): *q0-bound*, every method's closest approach is at q0 (no method
changes its clearance); *none clear*, no method is collision free; *informative*, neither.

**Formulas**
* a rate k/n with its 95 % **Wilson score interval** (``scipy.stats.binomtest(k, n).proportion_ci(
  method="wilson")``): ``(p̂ + z²/2n ± z sqrt(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n)``;
* the primary paired outcome, completed and collision free: with ``b`` instances where only A is clear and
  ``c`` where only B is, **McNemar's exact test** ``p = binomtest(b, b + c, 0.5)`` (two-sided; at 1/2 the
  binomial is symmetric, so this is twice the smaller tail), and the paired difference of rates
  ``(b − c)/n`` with the **exact conditional interval** that test inverts: the Clopper–Pearson interval
  [θ_L, θ_U] of θ = b/(b + c) (``proportion_ci(method="exact")``) carried to the difference as
  ``ψ̂ (2θ − 1)``, ψ̂ = (b + c)/n the observed discordant share; at level 1 − α it excludes 0 exactly when
  p < α, and it is conditional on ψ̂ (no discordant pair: the interval is [0, 0] and p = 1); the report gives
  it at the simultaneous level 1 − α/m over its m tests (Bonferroni), so an interval that excludes 0 has a
  Holm-adjusted p below α;
* its **power** (``mcnemar_power``): with a discordant share ψ and a difference δ, D ~ Bin(n, ψ)
  discordant pairs of which b ~ Bin(D, (ψ + δ)/2ψ), summed exactly over the exact test's rejection
  region at α; ``detectable_difference`` the smallest δ reaching 80 % (bisection), stated in the report at
  Holm's first-step level α/m (m the tests of the section) and each pair's own n;
* secondary, a metric such as the clearance, over the instances where **both** finished: differences A − B;
  a **win** is a difference at least the practical margin in A's favour, a **loss** one in B's, anything
  smaller a **tie**; the two-sided **sign test** on wins against losses (``binomtest(wins, wins + losses)``)
  and, on the same scale, the effect **(W − L)/n** with the same exact conditional interval (wins and losses
  the discordant pairs): an effect whose interval excludes 0 is one at least the margin wide, never one of
  numerical noise;
* **Holm**'s step-down adjustment over every test a report prints (``statsmodels.stats.multitest.
  multipletests(method="holm")``): the i-th smallest of m p-values times (m − i + 1), made monotone; every
  word "significant" is decided by the adjusted p.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.stats.multitest import multipletests

CONFIDENCE = 0.95
ALPHA = 0.05
POWER = 0.80
# claim 1, exact tracking: 1 nm, 1000 x the numeric manifold solver's stopping tolerance (1e-12 m), so the
# claim measures tracking, not the stopping rule; GPM's errors are 1e5 x larger
EXACT_TRACKING_M = 1e-9
NUMERIC_MANIFOLD_TOLERANCE_M = 1e-12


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


# ---------------------------------------------------------------------------------------------- outcomes

def instance_outcomes(cells: pd.DataFrame) -> pd.DataFrame:
    """One row per (scene, label) over the repeats: ok, clear, failed, collided, clearance (−∞ if failed),
    max_error (+∞ if failed), engaged, at_q0, repeats (see the module docstring)."""
    frame = cells.copy()
    ok_row = frame.status == "ok"
    frame["_clear"] = ok_row & (frame.min_clearance_m > 0) & (frame.collisions == 0)
    frame["_engaged"] = ~ok_row | (frame.get("max_H", pd.Series(np.nan, index=frame.index)).fillna(1.0) > 0)
    initial = frame.get("initial_clearance_m", pd.Series(np.nan, index=frame.index))
    frame["_at_q0"] = ok_row & (frame.min_clearance_m >= initial)
    frame["_ok"] = ok_row
    grouped = frame.groupby(["scene", "label"], sort=True)
    out = grouped.agg(ok=("_ok", "all"), clear=("_clear", "all"), engaged=("_engaged", "any"),
                      at_q0=("_at_q0", "all"), repeats=("_ok", "size"),
                      clearance=("min_clearance_m", "median"), max_error=("max_tracking_error_m", "median"))
    out["clearance"] = out.clearance.where(out.ok, -np.inf)
    out["max_error"] = out.max_error.where(out.ok, np.inf)
    out["clear"] = out.clear & out.ok
    out["at_q0"] = out.at_q0 & out.ok
    out["failed"] = ~out.ok
    out["collided"] = out.ok & ~out.clear
    return out.reset_index()


def executable_instances(cells: pd.DataFrame) -> pd.Series:
    """Per (label, scene): every repeat finished ok and is executable as timed (a failed run is not)."""
    yes = (cells.status == "ok") & (cells.executable_as_timed == 1.0)
    return yes.groupby([cells.label, cells.scene]).all()


def strata(outcomes: pd.DataFrame) -> pd.DataFrame:
    """Per scene: ``q0_bound`` (every method's closest approach at q0), ``none_clear`` (no method clear),
    ``informative`` (neither)."""
    per = outcomes.groupby("scene").agg(q0_bound=("at_q0", "all"), any_clear=("clear", "any"))
    per["none_clear"] = ~per.any_clear
    per["informative"] = ~per.q0_bound & ~per.none_clear
    return per[["q0_bound", "none_clear", "informative"]]


def _wide(outcomes: pd.DataFrame, column: str) -> pd.DataFrame:
    return outcomes.pivot(index="scene", columns="label", values=column)


# ------------------------------------------------------------------------------------ paired, binary

@dataclass(frozen=True)
class PairedBinary:
    """A against B on a yes/no outcome over the n instances both ran: ``both``, ``a_only`` (b),
    ``b_only`` (c), ``neither``; McNemar's exact p; the difference of rates with the exact conditional
    interval the test inverts; the parts of each method's "no" (``a_failed``, ``a_collided``, …); and the
    smallest difference the n detects at ``POWER`` at level ``alpha`` given the observed discordant share."""

    a: str
    b: str
    n: int
    both: int
    a_only: int
    b_only: int
    neither: int
    p: float
    difference: float
    low: float
    high: float
    detectable: float
    alpha: float = ALPHA
    a_failed: int = 0
    a_collided: int = 0
    b_failed: int = 0
    b_collided: int = 0


def mcnemar_exact(a_only: int, b_only: int) -> float:
    """Two-sided exact McNemar p: the binomial test of ``a_only`` of the ``a_only + b_only`` discordant
    pairs at 1/2 (1 with no discordant pair)."""
    discordant = a_only + b_only
    return float(stats.binomtest(a_only, discordant, 0.5).pvalue) if discordant else 1.0


def conditional_difference(first: int, second: int, n: int, confidence: float = CONFIDENCE
                           ) -> tuple[float, float, float]:
    """``(first − second)/n`` with the exact conditional interval the sign (McNemar) test inverts: the
    Clopper–Pearson interval [θ_L, θ_U] of θ = first/(first + second), carried to ``ψ̂ (2θ − 1)`` with
    ψ̂ = (first + second)/n (module docstring); (0, 0, 0) with no discordant pair, NaN with n = 0."""
    if n == 0:
        return float("nan"), float("nan"), float("nan")
    discordant = first + second
    if discordant == 0:
        return 0.0, 0.0, 0.0
    interval = stats.binomtest(int(first), int(discordant), 0.5).proportion_ci(confidence_level=confidence,
                                                                                method="exact")
    share = discordant / n
    return (first - second) / n, share * (2 * float(interval.low) - 1), share * (2 * float(interval.high) - 1)


def _lower_critical(discordant: np.ndarray, alpha: float) -> np.ndarray:
    """Per count D of discordant pairs, the largest k with ``2 P(Bin(D, 1/2) ≤ k) ≤ alpha`` (−1 if none): the
    exact two-sided test rejects at b ≤ k and at b ≥ D − k."""
    k = stats.binom.ppf(alpha / 2, discordant, 0.5)
    k = np.where(stats.binom.cdf(k, discordant, 0.5) <= alpha / 2 * (1 + 1e-12), k, k - 1)
    return np.maximum(k, -1)


def mcnemar_power(n: int, discordant_share: float, difference: float, alpha: float = ALPHA) -> float:
    """Power of the two-sided exact McNemar test over n pairs when a share ψ of the pairs is discordant and
    the rates differ by δ (|δ| ≤ ψ): ``Σ_D Bin(D; n, ψ) P(b ≤ k_D or b ≥ D − k_D | b ~ Bin(D, (ψ + δ)/2ψ))``."""
    if discordant_share <= 0 or abs(difference) > discordant_share:
        return 0.0
    share_first = (discordant_share + difference) / (2 * discordant_share)
    counts = np.arange(n + 1)
    k = _lower_critical(counts, alpha)
    reject = stats.binom.cdf(k, counts, share_first) + stats.binom.sf(counts - k - 1, counts, share_first)
    reject = np.where(k >= 0, reject, 0.0)
    return float(np.sum(stats.binom.pmf(counts, n, discordant_share) * reject))


def detectable_difference(n: int, discordant_share: float, alpha: float = ALPHA, power: float = POWER) -> float:
    """The smallest difference of rates δ ∈ (0, ψ] the exact McNemar test over n pairs detects with
    ``power`` when a share ψ is discordant; NaN if none does (even δ = ψ, every discordant pair one way)."""
    if n == 0 or discordant_share <= 0 or mcnemar_power(n, discordant_share, discordant_share, alpha) < power:
        return float("nan")
    low, high = 0.0, discordant_share
    for _ in range(30):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if mcnemar_power(n, discordant_share, mid, alpha) >= power else (mid, high)
    return high


def paired_binary(outcomes: pd.DataFrame, a: str, b: str, column: str = "clear", alpha: float | None = ALPHA
                  ) -> PairedBinary:
    """A against B on the yes/no ``column`` over the instances both methods ran (a failed run is a no, and
    counted as a failure in the parts), the detectable difference at level ``alpha`` (NaN with None: for a
    caller that sets the level later, ``family_report.compared_families``)."""
    wide = _wide(outcomes, column)
    both_ran = wide[[a, b]].dropna() if a in wide and b in wide else pd.DataFrame(columns=[a, b])
    x, y = both_ran[a].astype(bool).to_numpy(), both_ran[b].astype(bool).to_numpy()
    n11, n10, n01, n00 = int((x & y).sum()), int((x & ~y).sum()), int((~x & y).sum()), int((~x & ~y).sum())
    n = len(x)
    difference, low, high = conditional_difference(n10, n01, n)
    share = (n10 + n01) / n if n else 0.0
    parts = {}
    for part in ("failed", "collided"):
        values = _wide(outcomes, part).reindex(both_ran.index) if len(both_ran) else pd.DataFrame(columns=[a, b])
        for name, label in (("a", a), ("b", b)):
            parts[f"{name}_{part}"] = int(values[label].fillna(False).astype(bool).sum())
    detectable = detectable_difference(n, share, alpha) if alpha is not None else float("nan")
    return PairedBinary(a, b, n, n11, n10, n01, n00, mcnemar_exact(n10, n01), difference, low, high, detectable,
                        ALPHA if alpha is None else alpha, **parts)


# -------------------------------------------------------------------------------- paired, continuous

@dataclass(frozen=True)
class WinTieLoss:
    wins: int
    ties: int
    losses: int

    def __str__(self) -> str:
        return f"{self.wins} / {self.ties} / {self.losses}"


def win_tie_loss(differences: np.ndarray, margin: float, higher_is_better: bool = True) -> WinTieLoss:
    """Counts of differences A − B at least ``margin`` in A's favour (wins), in B's (losses), and smaller
    (ties); two failed runs (−∞ − −∞, NaN) are a tie."""
    d = np.asarray(differences, float)
    d = d if higher_is_better else -d
    decided = ~np.isnan(d)
    wins = int((decided & (d >= margin) & (d > 0)).sum())
    losses = int((decided & (d <= -margin) & (d < 0)).sum())
    return WinTieLoss(wins, len(d) - wins - losses, losses)


def sign_test(wins: int, losses: int) -> float:
    """Two-sided sign test p-value of ``wins`` against ``losses`` (ties dropped before); 1 with neither."""
    n = wins + losses
    return float(stats.binomtest(wins, n, 0.5).pvalue) if n else 1.0


def median_interval(differences: np.ndarray, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """The median of ``differences`` and its distribution-free interval from the order statistics
    (``scipy.stats.quantile_test``); ±∞ are ranks like any other (a failed run's), NaN are dropped."""
    d = np.asarray(differences, float)
    d = d[~np.isnan(d)]
    if len(d) == 0:
        return float("nan"), float("nan"), float("nan")
    if len(d) == 1:
        return float(d[0]), float("-inf"), float("inf")
    interval = stats.quantile_test(d, q=0.0, p=0.5).confidence_interval(confidence)
    return float(np.median(d)), float(interval.low), float(interval.high)


@dataclass(frozen=True)
class PairedMetric:
    """A against B on a metric over the instances where both finished: differences A − B, counts at the
    margin and at each sensitivity margin, the sign test at the margin, the effect (W − L)/n with its exact
    conditional interval, and how many instances were left out because a run failed (a failure is counted
    once, in the primary outcome)."""

    a: str
    b: str
    metric: str
    higher_is_better: bool
    pairs: int
    left_out: int
    margin: float
    counts: WinTieLoss
    p: float
    effect: float
    low: float
    high: float
    sensitivity: dict[float, WinTieLoss] = field(default_factory=dict)
    differences: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False, compare=False)


def paired_metric(outcomes: pd.DataFrame, a: str, b: str, column: str, margin: float, higher_is_better: bool = True,
                  sensitivity: tuple[float, ...] = ()) -> PairedMetric:
    """A against B on the outcome ``column`` over the instances both ran and both finished."""
    wide = _wide(outcomes, column)
    ran = _wide(outcomes, "ok")
    both = wide[[a, b]].dropna(how="any") if a in wide and b in wide else pd.DataFrame(columns=[a, b])
    finished = ran.loc[both.index, [a, b]].astype(bool).all(axis=1) if len(both) else pd.Series(dtype=bool)
    kept = both[finished.to_numpy()] if len(both) else both
    d = (kept[a] - kept[b]).to_numpy(float)
    counts = win_tie_loss(d, margin, higher_is_better)
    effect, low, high = conditional_difference(counts.wins, counts.losses, len(d))
    return PairedMetric(a, b, column, higher_is_better, len(d), len(both) - len(kept), margin, counts,
                        sign_test(counts.wins, counts.losses), effect, low, high,
                        {m: win_tie_loss(d, m, higher_is_better) for m in sensitivity}, d)


def holm(pvalues: list[float]) -> list[float]:
    """Holm-adjusted p-values (statsmodels' ``multipletests(method="holm")``), in the given order."""
    if not pvalues:
        return []
    return [float(v) for v in multipletests(np.asarray(pvalues, float), alpha=ALPHA, method="holm")[1]]


# ------------------------------------------------------------------------------------------ claims

@dataclass(frozen=True)
class ClaimRate:
    """A claim over a family as an estimated rate: what it estimates, over which instances."""

    number: str
    estimand: str
    rate: Rate
    note: str = ""


def claim_rates(cells: pd.DataFrame, label: str = "stepwise") -> list[ClaimRate]:
    """Claims 1 and 2 over the family's instances (a failed run counts against them): claim 1 over every
    instance, claim 2 over every instance and over those where the criterion engaged for ``label``."""
    out = instance_outcomes(cells)
    mine = out[out.label == label]
    if mine.empty:
        return []
    n = len(mine)
    exact = mine.ok & (mine.max_error <= EXACT_TRACKING_M)
    worst = mine.max_error[mine.ok].max() if mine.ok.any() else float("nan")
    engaged = mine[mine.engaged]
    return [
        ClaimRate("1", f"share of the instances where {label}'s max tracking error is ≤ {EXACT_TRACKING_M:g} m "
                       f"(1000 × the numeric manifold's stopping tolerance, {NUMERIC_MANIFOLD_TOLERANCE_M:g} m)",
                  wilson(int(exact.sum()), n), f"largest max error on an ok instance: {worst:.3g} m"),
        ClaimRate("2", f"share of all the instances where {label} is collision free", wilson(int(mine.clear.sum()), n),
                  f"criterion never engaged on {n - len(engaged)} of {n}"),
        ClaimRate("2", f"share of the instances where {label}'s criterion engaged (d_min ≤ λ at some sample) on "
                       "which it is collision free", wilson(int(engaged.clear.sum()), len(engaged))),
    ]
