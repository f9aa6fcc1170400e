"""``redbench compare A B``: the change of every metric per cell present in both stores; ``redbench compare DIR
--methods A B``: two methods of one store, paired per scene and repeat, judged the same way.

Cells are matched on (scene, method, parameters, repeat), so stores from two commits (whose
keys differ by code version) compare. A regression is a cell that was ok in A and is not in
B, or a metric that got worse by more than ``threshold`` (relative) plus ``ABS_TOL`` of its
unit: larger for lower-is-better metrics, smaller for the clearances. Timing metrics count
only with ``timing=True`` (machines differ).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import pandas as pd

from redbench.running.export import cells_frame
from redbench.running.metrics import METRIC_COLUMNS, TIMING_COLUMNS

MATCH = ["scene", "method", "params", "repeat"]
HIGHER_IS_BETTER = {"min_clearance_m", "min_clearance_after_q0_m", "initial_clearance_m", "min_dmin_m",
                    "executable_as_timed", "executable_in_motion", "on_path"}
# records, not results: the samples, the timed runs, the grid a duration was computed on
NOT_COMPARED = {"steps", "timed_runs", "time_optimal_gridpoints"}
ABS_TOL = {"max_tracking_error_m": 1e-12, "rms_tracking_error_m": 1e-12, "min_clearance_m": 1e-12,
           "min_clearance_after_q0_m": 1e-12, "initial_clearance_m": 1e-12, "min_dmin_m": 1e-12, "collisions": 0.0}


@dataclass
class Comparison:
    changes: pd.DataFrame  # one row per (cell, metric) present in both
    regressions: pd.DataFrame
    only_a: pd.DataFrame
    only_b: pd.DataFrame
    cross_machine: int = 0  # cells whose step times come from different CPUs or hosts: not judged
    origin_changes: tuple[str, ...] = ()  # methods whose origin (built-in, distribution and version, file) differs


def _machine(where: str) -> tuple | None:
    """(host, CPU, processors) of an exported ``timed_on``, None if not recorded."""
    if not isinstance(where, str) or not where:
        return None
    data = json.loads(where)
    return data.get("host"), data.get("cpu"), data.get("cpus")


def _finite(value) -> bool:
    return value is not None and not pd.isna(value) and math.isfinite(float(value))


def _paired_changes(merged: pd.DataFrame, match: list[str], threshold: float, timing: bool) -> tuple[list, int]:
    """One row per (pair of cells, metric) of ``merged`` (A's columns ``_a``, B's ``_b``): the change and whether
    B is worse beyond ``threshold`` (relative) plus ``ABS_TOL``; the number of pairs timed on different
    machines (their step times not compared)."""
    rows = []
    cross_machine = 0
    for r in merged.itertuples(index=False):
        rec = r._asdict()
        status_a, status_b = rec["status_a"], rec["status_b"]
        machines = _machine(rec.get("timed_on_a")), _machine(rec.get("timed_on_b"))
        same_machine = machines[0] == machines[1]
        cross_machine += timing and not same_machine
        if status_a == "ok" and status_b != "ok":
            rows.append({**{k: rec[k] for k in match}, "metric": "status", "a": status_a, "b": status_b,
                         "change": float("nan"), "regression": True})
            continue
        for m in METRIC_COLUMNS:
            if m in NOT_COMPARED or (m in TIMING_COLUMNS and not (timing and same_machine)):
                continue  # step times compare only when asked for, and only from the same machine
            va, vb = rec[f"{m}_a"], rec[f"{m}_b"]
            finite_a, finite_b = _finite(va), _finite(vb)
            if finite_a and not finite_b and status_b == "ok":  # a number lost is the worst regression
                rows.append({**{k: rec[k] for k in match}, "metric": m, "a": va, "b": vb, "change": float("nan"),
                             "regression": True})
                continue
            if not (finite_a and finite_b):
                continue
            tol = threshold * abs(va) + ABS_TOL.get(m, 0.0)
            worse = (vb < va - tol) if m in HIGHER_IS_BETTER else (vb > va + tol)
            better = (vb > va + tol) if m in HIGHER_IS_BETTER else (vb < va - tol)
            rel = (vb - va) / abs(va) if va else (0.0 if vb == va else float("inf"))
            rows.append({**{k: rec[k] for k in match}, "metric": m, "a": va, "b": vb, "change": rel,
                         "regression": bool(worse), "better": bool(better)})
    return rows, cross_machine


def compare(dir_a, dir_b, threshold: float = 0.05, timing: bool = False) -> Comparison:
    a, b = cells_frame(dir_a), cells_frame(dir_b)
    merged = a.merge(b, on=MATCH, how="outer", suffixes=("_a", "_b"), indicator=True)
    only_a = merged[merged._merge == "left_only"][MATCH].reset_index(drop=True)
    only_b = merged[merged._merge == "right_only"][MATCH].reset_index(drop=True)
    rows, cross_machine = _paired_changes(merged[merged._merge == "both"], MATCH, threshold, timing)
    changes = pd.DataFrame(rows, columns=[*MATCH, "metric", "a", "b", "change", "regression"])
    changes = changes.sort_values([*MATCH, "metric"], kind="stable").reset_index(drop=True)
    origins_a = a.drop_duplicates("method").set_index("method").method_origin
    origins_b = b.drop_duplicates("method").set_index("method").method_origin
    differ = tuple(sorted(m for m in set(origins_a.index) & set(origins_b.index) if origins_a[m] != origins_b[m]))
    return Comparison(changes, changes[changes.regression].reset_index(drop=True), only_a, only_b, cross_machine,
                      tuple(f"{m}: {origins_a[m] or 'not recorded'} -> {origins_b[m] or 'not recorded'}"
                            for m in differ))


def compare_methods(directory, label_a: str, label_b: str, threshold: float = 0.05,
                    timing: bool = False) -> pd.DataFrame:
    """Two methods of one store, paired per scene and repeat (the latest run's cells): one row per pair and
    metric with A's and B's values, the relative change and whether B is worse or better beyond ``threshold``
    (as store-to-store ``compare`` judges a change; within it, a tie). A label is a method name, or a method and
    its parameters as the reports print them (``qp {"substep_rule":"fixed"}``)."""
    from redbench.errors import RedbenchError
    from redbench.running.export import cell_label

    frame = cells_frame(directory)
    frame = frame.assign(label=[cell_label(m, p) for m, p in zip(frame.method, frame.params)])
    chosen = []
    for label in (label_a, label_b):
        exact = frame[frame.label == label]
        by_name = frame[frame.method == label]
        if exact.empty and by_name.label.nunique() > 1:
            raise RedbenchError(f"--methods {label}: {by_name.label.nunique()} parameter sets in {directory}; name "
                                f"one: {'; '.join(sorted(by_name.label.unique()))}")
        picked = exact if not exact.empty else by_name
        if picked.empty:
            raise RedbenchError(f"--methods {label}: not in {directory}; its methods: "
                                f"{', '.join(sorted(frame.label.unique()))}")
        chosen.append(picked)
    if chosen[0].label.iloc[0] == chosen[1].label.iloc[0]:
        raise RedbenchError(f"--methods {label_a} {label_b}: the same cells twice; name two different methods")
    merged = chosen[0].merge(chosen[1], on=["scene", "repeat"], suffixes=("_a", "_b"))
    rows, _ = _paired_changes(merged, ["scene", "repeat"], threshold, timing)
    columns = ["scene", "repeat", "metric", "a", "b", "change", "regression", "better"]
    return pd.DataFrame(rows, columns=columns).sort_values(["metric", "scene", "repeat"]).reset_index(drop=True)


def describe_methods(changes: pd.DataFrame, label_a: str, label_b: str, threshold: float) -> str:
    """Per metric: over how many paired cells, in how many B is better, worse or tied with A (beyond or within
    ``threshold``), and the median of B − A; then each pair where B is worse. Counts, not a test: the store's
    report gives the paired statistics."""
    pairs = changes[["scene", "repeat"]].drop_duplicates().shape[0]
    lines = [f"{label_b} (B) against {label_a} (A): {pairs} scene(s) × repeat(s) where both ran; a change within "
             f"{threshold:.0%} (plus each metric's absolute tolerance) is a tie",
             f"  {'metric':<34} {'pairs':>5} {'B better':>9} {'B worse':>8} {'tie':>5} {'median B − A':>14}"]
    for metric, group in changes.groupby("metric", sort=True):
        numeric = group[group.metric != "status"]
        median = (pd.to_numeric(numeric.b) - pd.to_numeric(numeric.a)).median() if len(numeric) else float("nan")
        better = int(group.better.fillna(False).astype(bool).sum())
        worse = int(group.regression.sum())
        lines.append(f"  {metric:<34} {len(group):>5} {better:>9} {worse:>8} {len(group) - better - worse:>5} "
                     f"{median:>14.4g}")
    for r in changes[changes.regression].itertuples(index=False):
        shown = f"{r.a} -> {r.b}" if r.metric == "status" else f"{float(r.a):.6g} -> {float(r.b):.6g}"
        lines.append(f"  B worse: {r.scene}#{r.repeat} {r.metric} {shown}")
    return "\n".join(lines)


def describe(result: Comparison, threshold: float) -> str:
    lines = [f"{result.changes[MATCH].drop_duplicates().shape[0]} cells in both stores, "
             f"{len(result.regressions)} regression(s) beyond {threshold:.0%}"]
    for r in result.regressions.itertuples(index=False):
        label = f"{r.scene}/{r.method}{'' if r.params == '{}' else ' ' + r.params}#{r.repeat}"
        if r.metric == "status":
            lines.append(f"  REGRESSION {label}: status {r.a} -> {r.b}")
        else:
            change = "not finite" if not _finite(r.b) else f"{r.change:+.1%}"
            lines.append(f"  REGRESSION {label}: {r.metric} {r.a:.6g} -> {r.b:.6g} ({change})")
    if result.cross_machine:
        lines.append(f"  {result.cross_machine} cell(s) were timed on different machines (host, CPU or processors) in "
                     "A and B: their step times are not compared")
    for change in result.origin_changes:
        lines.append(f"  method origin differs: {change}")
    for name, frame in (("only in A", result.only_a), ("only in B", result.only_b)):
        for r in frame.itertuples(index=False):
            lines.append(f"  {name}: {r.scene}/{r.method}{'' if r.params == '{}' else ' ' + r.params}#{r.repeat}")
    return "\n".join(lines)
