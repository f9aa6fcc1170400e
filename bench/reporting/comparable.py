"""Which cells are ranked: a cell is *comparable* when it finished (``ok``), stayed on the path and did not
stall (``running.metrics``: ``on_path``, ``stalled``). The others are shown, marked, never best: a clearance
or a smoothness figure of a cell that left the path, or that held still, is not comparable with one that
followed it. A store written before these flags existed has none: its ok cells count as comparable. A
per-scene table also leaves out of its bold the rows that collide (``rankable``): a smoothness figure of a
trajectory through an obstacle is not one a collision-free trajectory can be measured against; the summary
keeps its collision-free share beside the ratios instead.

Ties: within a column, every comparable value within the column's practical margin of the best is bold
(``TIE_MARGINS``, SI units: 1 mm of clearance, ``PRACTICAL_MARGINS``; 0.1 mm of max tracking error,
``TRACKING_MARGIN_M``); a column without a declared margin ties
on the printed value (three significant digits). When every comparable row ties, none is bold: the column
separates nothing.
"""

from __future__ import annotations

import math

import pandas as pd

from redbench.running.metrics import PRACTICAL_MARGINS

# a max tracking error within 0.1 mm of the best ties: the paper's own end-point tolerance for the improved GPM
# (§5), of the order of an arm's repeatability; below it, 1e-13 mm against 1e-8 mm separates numerics, not methods
TRACKING_MARGIN_M = 1e-4
TIE_MARGINS = {**PRACTICAL_MARGINS, "max_tracking_error_m": TRACKING_MARGIN_M}


def _flag(cells: pd.DataFrame, column: str) -> pd.Series:
    return cells[column] if column in cells else pd.Series(float("nan"), index=cells.index)


def comparable(cells: pd.DataFrame) -> pd.Series:
    """Per cell: ok, not off the path (``on_path`` ≠ 0) and not stalled (``stalled`` ≠ 1)."""
    return (cells.status == "ok") & (_flag(cells, "on_path") != 0) & (_flag(cells, "stalled") != 1)


def rankable(cells: pd.DataFrame) -> pd.Series:
    """Per cell: comparable and collision free (``collisions`` = 0): what a per-scene table's bold ranks."""
    return comparable(cells) & (cells.collisions.fillna(0) == 0)


def marks(cells: pd.DataFrame) -> list[str]:
    """What keeps a group of ok cells out of the ranking, in words: "off the path", "stalled", and the library's
    own failure signals the methods counted (``library_failures`` in their diagnostics)."""
    ok = cells[cells.status == "ok"]
    out = []
    if (_flag(ok, "on_path") == 0).any():
        out.append("off the path")
    if (_flag(ok, "stalled") == 1).any():
        out.append("stalled")
    failures = sum(float((d or {}).get("library_failures", 0)) for d in ok.get("diagnostics", []))
    if failures:
        out.append(f"{failures:g} library failures")
    return out


def tied_best(values: list[float | None], lower: bool, margin: float | None, shown) -> set[int]:
    """Indices of the values to bold: the comparable values (None or NaN: not comparable) within ``margin`` of
    the best, or equal to it as ``shown`` prints them when there is no margin; empty when every comparable
    value ties."""
    candidates = [(i, v) for i, v in enumerate(values) if v is not None and not math.isnan(v)]
    if not candidates:
        return set()
    best = min(v for _, v in candidates) if lower else max(v for _, v in candidates)
    if margin is None:
        tied = {i for i, v in candidates if shown(v) == shown(best)}
    else:
        tied = {i for i, v in candidates if abs(v - best) < margin}
    return set() if len(candidates) > 1 and len(tied) == len(candidates) else tied
