"""The data of the explorer, from the store alone: JSON-able dicts and lists.

Numbers are the stored ones: metrics as JSON numbers (Python's shortest repr, which reads back to
the same float64), series as base64 of their little-endian float64 bytes (decoded exactly in the
page). A non-finite metric becomes ``null`` (shown as "–", never as a number). Strings are stored
text, which the page only ever sets as text (never as HTML).
"""

from __future__ import annotations

import base64
import datetime as dt
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from redbench.errors import RedbenchError
from redbench.problem.instance_names import family_of, split_instance_name
from redbench.reporting.best_gaps import stored_optima
from redbench.reporting.compare import compare, describe
from redbench.reporting.explorer.paired_payload import paired_payload
from redbench.reporting.family_stats import wilson
from redbench.reporting.machines import machine_label
from redbench.reporting.results_view import ResultsView
from redbench.running.metrics import METRIC_COLUMNS, Series
from redbench.running.store import Store

ID_COLUMNS = ("id", "key", "scene", "family", "robot", "method", "params", "label", "repeat", "status", "message",
              "series", "resolved_params", "method_origin", "diagnostics", "timed_on")
# the metric columns the cell table shows at first (the page lets a user add any other)
SHOWN_METRICS = ("max_tracking_error_m", "max_orientation_error_rad", "min_clearance_m", "collisions",
                 "velocity_fluctuation", "velocity_variation", "joint_travel_per_m", "median_step_s")
# a comparison page lists every change that is not exactly zero, up to this many (regressions always)
MAX_CHANGES = 20000


def number(value) -> float | None:
    """A finite float, or None for a missing or non-finite value."""
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def metric_unit(name: str) -> str:
    """The unit in a metric's name (``_m``, ``_s``, ``_rad``), else the metric docstring's own."""
    prismatic = name.endswith("_prismatic")
    stem = name.removesuffix("_prismatic")
    base = {"velocity_fluctuation": "{u}/s", "rms_joint_acceleration": "{u}/s²", "max_joint_speed": "{u}/s",
            "max_joint_step": "{u}", "velocity_variation": "{u}/s", "joint_travel_per_m": "{u}/m"}.get(stem)
    if base is not None:  # before the suffixes: joint_travel_per_m is rad/m, not m
        return base.format(u="m" if prismatic else "rad")
    for suffix, unit in (("_m", "m"), ("_s", "s"), ("_rad", "rad")):
        if name.endswith(suffix):
            return unit
    if name in ("collisions", "longest_stall_samples"):
        return "samples"
    return ""  # steps, timed_runs, final_H, max_H


# what a reader expects to read (SI unit → shown unit, factor): lengths in mm, angles in mrad, step times in µs
DISPLAY_UNITS = {"m": ("mm", 1e3), "rad": ("mrad", 1e3)}
STEP_TIMES = ("median_step_s", "p90_step_s")
# errors that span decades across methods (1e-13 to 1e-2 m): their distributions on a log scale by default
LOG_BY_DEFAULT = ("max_tracking_error_m", "rms_tracking_error_m", "max_orientation_error_rad", "median_step_s",
                  "p90_step_s", "total_s")
LABELS = {"stalled": "stalled (1: yes)", "on_path": "on the path (1: yes)",
          "longest_stall_samples": "longest stall", "final_H": "final H_v", "max_H": "max H_v", "sum_H": "Σ H_v",
          "min_dmin_m": "min d_min",
          "sum_H_after_q0": "Σ H_v after q0",
          "executable_as_timed": "executable as timed, rest to rest (1: yes)",
          "executable_in_motion": "executable between the samples, ends not charged (1: yes)",
          "acceleration_limit_ratio": "acceleration limit ratio, rest to rest",
          "jerk_limit_ratio": "jerk limit ratio, rest to rest",
          "acceleration_limit_ratio_in_motion": "acceleration limit ratio, between the samples",
          "jerk_limit_ratio_in_motion": "jerk limit ratio, between the samples",
          "time_optimal_gridpoints": "time-optimal duration's grid (points)", "timed_runs": "timed runs",
          "rms_tracking_error_m": "RMS tracking error", "rms_joint_acceleration": "RMS joint acceleration",
          "joint_travel_per_m": "joint travel per metre of path", "median_step_s": "median step time",
          "p90_step_s": "90th percentile step time", "total_s": "total run time",
          "time_optimal_duration_s": "time-optimal duration"}


def metric_display(name: str) -> dict:
    """How the page shows a metric: ``label`` (words), ``display_unit`` and ``scale`` (the shown value is the
    stored one × scale; the stored value stays in ``title`` and ``data-value``), ``log`` (its distribution on a
    log scale by default)."""
    unit = metric_unit(name)
    stem = name.removesuffix("_prismatic")
    label = LABELS.get(stem) or stem.removesuffix("_m").removesuffix("_s").removesuffix("_rad").replace("_", " ")
    if name.endswith("_prismatic"):
        label += " (prismatic joints)"
    shown, scale = DISPLAY_UNITS.get(unit, (unit, 1.0))
    if name in STEP_TIMES:
        shown, scale = "µs", 1e6
    elif unit == "s":
        shown, scale = "s", 1.0
    return {"label": label, "display_unit": shown, "scale": scale, "log": name in LOG_BY_DEFAULT}


def metrics_meta() -> list[dict]:
    return [{"name": m, "unit": metric_unit(m), **metric_display(m)} for m in METRIC_COLUMNS]


def _joint_limits(spec, robot) -> dict[str, list[float]]:
    """The joint limits the harness judged the scene's cells by (``robot``'s, tightened by the scene), per kind
    given: velocity, acceleration, jerk (SI)."""
    from redbench.problem.problem import scene_limits

    limits = scene_limits(spec, robot)
    return {kind: limits.of(kind).tolist() for kind in ("velocity", "acceleration", "jerk")
            if limits.of(kind) is not None}


def _marks(scene: str, spec, visuals=None) -> dict:
    """The joint limits (``_joint_limits``) and what the 3-D replay draws (``replay_model``, with ``visuals`` the
    robot's visual meshes) of ``scene``, its robot as the scene builds it (a registered robot, a plugin's or an
    inline ``[robot]`` table); where the scene no longer loads, no limits and the replay says why."""
    from redbench.problem.catalog import load_problem
    from redbench.reporting.explorer.replay_model import replay_model

    try:
        problem = load_problem(scene)
    except RedbenchError as exc:
        return {"limits": {}, "replay": {"reason": f"the scene no longer loads: {str(exc).splitlines()[0]}"}}
    return {"limits": _joint_limits(spec, problem.robot), "replay": replay_model(problem, visuals)}


def scene_facts(scenes: list[str], with_marks: set[str], visuals=None) -> dict[str, dict]:
    """Per scene: its robot, and for the scenes in ``with_marks`` (those with a stored series) the
    criterion threshold λ (m) and the collision boundary r of ``d_min`` (m: the largest obstacle
    radius where ``d_min`` is measured from obstacle centres, 0 where from surfaces), the joint limits and what
    the 3-D replay draws (``_marks``), read from the scene or family file as it is now. A file that has gone or
    no longer reads gives ``robot: null``."""
    from redbench.problem.catalog import read_any_scene as read_scene
    from redbench.problem.families import load_family, resolve_family_path

    robots: dict[str, str | None] = {}
    out: dict[str, dict] = {}
    for scene in scenes:
        family = family_of(scene)
        facts: dict = {"robot": None}
        try:
            if scene in with_marks:
                spec = read_scene(scene)
                facts["robot"] = spec.robot
                radius = max((o.centre_offset for o in spec.obstacles if o.criterion), default=0.0)
                facts.update(lambda_m=spec.criterion.lam, r_m=radius if spec.criterion.dmin == "centre" else 0.0,
                             dmin=spec.criterion.dmin, **_marks(scene, spec, visuals))
            elif family != scene:
                if family not in robots:
                    robots[family] = load_family(resolve_family_path(family)).robot
                facts["robot"] = robots[family]
            else:
                facts["robot"] = read_scene(scene).robot
        except RedbenchError:
            pass
        out[scene] = facts
    return out


def cells_payload(view: ResultsView, visuals=None) -> tuple[dict, list[tuple[int, str]]]:
    """The cell table and run facts; and (id, key) of every cell with a stored series. ``visuals`` (a
    ``replay_meshes.VisualMeshes``) collects the robots' visual meshes for the replay."""
    cells = view.cells
    keys_with_series = view.store.series_keys()
    scenes = sorted(cells.scene.unique()) if not cells.empty else []
    marked = set(cells.scene[cells.key.isin(keys_with_series)]) if not cells.empty else set()
    facts = scene_facts(scenes, marked, visuals)
    for scene, best in stored_optima(view).items():  # the best achievable, drawn beside a cell's own series
        if scene in facts and scene in marked:
            facts[scene]["best"] = {"clearance": best["max_min_clearance"]["clearance"].tolist(),
                                    "h": best["least_criterion"]["h"].tolist(),
                                    "clearance_m": best["max_min_clearance"]["value"],
                                    "sum_h": best["least_criterion"]["value"]}
    rows, with_series = [], []
    for i, r in enumerate(cells.itertuples(index=False)):
        has_series = r.key in keys_with_series
        if has_series:
            with_series.append((i, r.key))
        rows.append([i, r.key, r.scene, family_of(r.scene), facts[r.scene]["robot"], r.method, r.params, r.label,
                     int(r.repeat), r.status, r.message, has_series, r.resolved_params, r.method_origin,
                     json.dumps(r.diagnostics, sort_keys=True) if r.diagnostics else "",
                     machine_label(r.timed_on) if r.timed_on else "",
                     *(number(getattr(r, m)) for m in METRIC_COLUMNS)])
    run = view.run
    payload = {
        "run": {"matrix": run["matrix"], "started": _iso(run["started"]), "code_version": run["code_version"],
                "store": str(view.directory / "results.sqlite"), "cells": len(rows),
                "generated": _iso(dt.datetime.now().timestamp())},
        "metrics": metrics_meta(),
        "shown_metrics": list(SHOWN_METRICS),
        "columns": [*ID_COLUMNS, *METRIC_COLUMNS],
        "rows": rows,
        "scenes": {s: f for s, f in facts.items() if s in marked},
        "groups": group_summaries(cells),
        "paired": paired_payload(cells, (run.get("environment") or {}).get("margins")) if not cells.empty else None,
    }
    return payload, with_series


def group_summaries(cells: pd.DataFrame) -> list[dict]:
    """Per family (its instances pooled) or hand-made scene, per method and parameter set: cells,
    ok, success and collision-free rates over the instances with 95 % Wilson intervals, medians of
    the shown metrics over the ok cells."""
    if cells.empty:
        return []
    marked = cells.assign(group=cells.scene.map(family_of))
    out = []
    for (group, label), g in marked.groupby(["group", "label"], sort=True):
        ok = g[g.status == "ok"]
        n = int(g.scene.nunique())
        success = wilson(int(ok.scene.nunique()), n)
        clear = wilson(int(ok[(ok.min_clearance_m > 0) & (ok.collisions == 0)].scene.nunique()), n)
        out.append({"group": group, "kind": "family" if split_instance_name(g.scene.iloc[0]) else "scene",
                    "label": label, "cells": len(g), "instances": n, "ok": len(ok),
                    "success": [success.k, success.n, number(success.low), number(success.high)],
                    "collision_free": [clear.k, clear.n, number(clear.low), number(clear.high)],
                    "medians": {m: number(ok[m].median()) if not ok.empty else None for m in SHOWN_METRICS}})
    return out


def _b64(values: np.ndarray | None) -> str | None:
    if values is None:
        return None
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f8").tobytes()).decode("ascii")


def series_payload(series: Series) -> dict:
    """One cell's stored series: base64 little-endian float64 columns (``q``, ``target``,
    ``end_point`` row-major, N × joints and N × 3), ``contacts`` as integers."""
    return {"samples": len(series.t), "joints": int(series.q.shape[1]),
            **{c: _b64(getattr(series, c)) for c in ("t", "q", "target", "end_point", "d_min", "clearance", "h",
                                                     "step_s", "orientation_error")},
            "contacts": [int(c) for c in series.contacts]}


def baseline_cells(store: Store, rows: list[list]) -> list[tuple[int, dict]]:
    """For each cell of ``rows`` (the cell table) that the baseline ``store``'s latest run also has
    (matched on scene, method, parameters, repeat, as ``compare`` does): its id here and the
    baseline cell's key, status, message, provenance and metrics."""
    latest = store.latest_run()
    found = {(c["scene"], c["method"], c["params"], c["repeat"]): c
             for c in store.cells(None if latest is None else latest["id"])}
    i = {c: ID_COLUMNS.index(c) for c in ("id", "scene", "method", "params", "repeat")}
    out = []
    for row in rows:
        cell = found.get((row[i["scene"]], row[i["method"]], row[i["params"]], row[i["repeat"]]))
        if cell is not None:
            out.append((row[i["id"]], {
                **{c: cell[c] for c in ("key", "status", "message", "resolved_params", "method_origin")},
                "metrics": {m: number(cell["metrics"].get(m)) for m in METRIC_COLUMNS}}))
    return out


def comparison_payload(baseline: Path, directory: Path, threshold: float) -> dict:
    """``redbench compare BASELINE DIRECTORY`` as data: the summary, every regression, the changes
    that are not exactly zero (at most ``MAX_CHANGES``), the cells only in one store."""
    result = compare(baseline, directory, threshold=threshold)

    def records(frame: pd.DataFrame) -> list[list]:
        return [[r.scene, r.method, r.params, int(r.repeat), r.metric,
                 r.a if r.metric == "status" else number(r.a), r.b if r.metric == "status" else number(r.b),
                 number(r.change), bool(r.regression)] for r in frame.itertuples(index=False)]

    changed = result.changes[(result.changes.metric == "status") | (result.changes.a != result.changes.b)]
    return {"a": str(baseline), "b": str(directory), "threshold": threshold,
            "summary": describe(result, threshold).splitlines()[0],
            "regressions": records(result.regressions),
            "changes": records(changed.head(MAX_CHANGES)), "changes_total": len(changed),
            "only_a": [[r.scene, r.method, r.params, int(r.repeat)] for r in result.only_a.itertuples(index=False)],
            "only_b": [[r.scene, r.method, r.params, int(r.repeat)] for r in result.only_b.itertuples(index=False)]}


def _iso(timestamp: float | None) -> str | None:
    return None if timestamp is None else dt.datetime.fromtimestamp(timestamp).isoformat(timespec="seconds")
