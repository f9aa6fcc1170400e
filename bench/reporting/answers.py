"""A report's first section, "What this run shows": per scene, which method leads on each outcome a reader asks
about (tracks the path best, keeps the most clearance, moves most smoothly, is executable as timed, costs least
per step), read off the same numbers and the same ranking rules as the per-scene tables below it
(``reporting.comparable``: only rows that finished, stayed on the path, did not stall and did not collide are
ranked; values within a column's practical margin of the best, or equal as printed, tie). Ties are named as
ties; a column where every ranked row ties says so; a scene with no ranked row says why.
"""

from __future__ import annotations

import math

import pandas as pd

from redbench.reporting.comparable import TIE_MARGINS, rankable, tied_best
from redbench.reporting.document import Table

# (outcome in words, column, scale to the shown unit, lower is better, unit shown)
OUTCOMES = (
    ("tracks best", "max_tracking_error_m", 1e3, True, "mm max error"),
    ("most clearance", "min_clearance_m", 1e3, False, "mm min clearance"),
    ("smoothest", "velocity_variation", 1.0, True, "rad/s velocity variation"),
    ("least joint travel", "joint_travel_per_m", 1.0, True, "rad/m"),
    ("cheapest step", "median_step_s", 1e6, True, "µs median step"),
)
MAX_NAMED = 3  # more tied leaders than this are counted, not listed


def _shown(value: float) -> str:
    return f"{value:.3g}"


def leaders(rows: pd.DataFrame, column: str, scale: float, lower: bool, unit: str) -> str:
    """The tied-best labels of one column over the ranked rows (medians over repeats), with the best value."""
    if column not in rows:  # a store written before the metric existed
        return "–"
    medians = rows.groupby("label")[column].median().dropna()
    if medians.empty:
        return "–"
    labels, values = list(medians.index), [float(v) * scale for v in medians]
    margin = TIE_MARGINS.get(column)
    tied = sorted(tied_best(values, lower, None if margin is None else margin * scale, _shown))
    if len(labels) == 1:
        return f"{labels[0]}, the only ranked row ({_shown(values[0])} {unit})"
    if not tied:
        return f"all {len(labels)} tie"
    best = min(values) if lower else max(values)
    names = [labels[i] for i in tied]
    others = [label for i, label in enumerate(labels) if i not in tied]
    named = (", ".join(names) if len(names) <= MAX_NAMED else
             f"all but {', '.join(others)}" if len(others) <= MAX_NAMED else f"{len(names)} of {len(labels)} tie")
    return f"{named} ({_shown(best)} {unit})"


def answers_table(cells: pd.DataFrame, scenes: list[str]) -> Table:
    """One row per scene: the leaders of each outcome among its ranked rows, which rows are executable as timed
    against the robot's published limits, and how many rows were not ranked (and why)."""
    rows = []
    for scene in scenes:
        group = cells[cells.scene == scene]
        ranked = group[rankable(group)]
        # a label is ranked only if every one of its cells is
        whole = {label for label, g in group.groupby("label") if rankable(g).all()}
        ranked = ranked[ranked.label.isin(whole)]
        left_out = sorted(set(group.label) - whole)
        if ranked.empty:
            rows.append([scene, *(["–"] * (len(OUTCOMES) + 1)), f"no row ranked: {len(left_out)} failed, left the "
                         "path, stalled or collided"])
            continue
        cols = [leaders(ranked, col, scale, lower, unit) for _, col, scale, lower, unit in OUTCOMES]
        executable = ranked.groupby("label").executable_as_timed.min() if "executable_as_timed" in ranked else None
        if executable is None or executable.isna().all():
            exe = "not available (needs velocity and acceleration limits)"
        else:
            yes = [label for label, v in executable.items() if not math.isnan(v) and v == 1]
            exe = ("none" if not yes else "all ranked" if len(yes) == len(executable) else
                   ", ".join(yes) if len(yes) <= MAX_NAMED else f"{len(yes)} of {len(executable)}")
        note = (f"{len(left_out)} not ranked (failed, off the path, stalled or collided): "
                + (", ".join(left_out) if len(left_out) <= MAX_NAMED else f"{len(left_out)} rows")) if left_out else ""
        rows.append([scene, *cols, exe, note])
    return Table("What this run shows: per scene, the method (row of the per-scene table) that leads on each outcome "
                 "among the rows that finished, stayed on the path, did not stall and did not collide, with every "
                 "row that ties it (within 0.1 mm of max error and 1 mm of clearance; elsewhere the same value to "
                 "three digits); 'all tie' "
                 "where the column separates no ranked row. Executable: ranked rows within every published joint "
                 "limit as timed. The per-scene tables below hold every number",
                 ["scene", *(o[0] for o in OUTCOMES), "executable as timed", "not ranked"], rows)
