"""Export a store to one row per cell (CSV or Parquet), sorted so that exports diff cleanly."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from redbench.errors import RedbenchError
from redbench.outputs import write_atomically, writing
from redbench.problem.instance_names import family_of
from redbench.running.metrics import METRIC_COLUMNS
from redbench.running.store import Store

ID_COLUMNS = ("scene", "method", "params", "repeat", "status", "message")
# every parameter value used; where the method came from; what the method reported about itself
PROVENANCE_COLUMNS = ("resolved_params", "method_origin", "diagnostics", "timed_on")  # timed_on: JSON
# the perturbation probe (running.robustness): knife_edge True/False (empty: no probe, or it timed out), the
# outcomes that flipped, how far (rad or m) the probe's trajectory moved from the nominal one
ROBUSTNESS_COLUMNS = ("knife_edge", "knife_edge_flips", "probe_max_dq")


def cell_label(method: str, params: str) -> str:
    """A row's label in the reports and exports: the method, then its canonical parameters (JSON) unless they
    are ``{}``."""
    return method if params == "{}" else f"{method} {params}"


def robustness_fields(record: dict | None) -> dict:
    """The export's :data:`ROBUSTNESS_COLUMNS` of a cell's probe record."""
    record = record or {}
    return {"knife_edge": record.get("knife_edge"), "knife_edge_flips": " ".join(record.get("flips", [])),
            "probe_max_dq": record.get("max_dq")}


def cells_frame(directory: str | Path, all_runs: bool = False) -> pd.DataFrame:
    """The cells of the store's latest run's matrix (or every stored cell), one row each."""
    path = Path(directory) / "results.sqlite"
    if not path.is_file():
        raise RedbenchError(f"no results store at {path}")
    store = Store(directory, readonly=True)
    try:
        latest = store.latest_run()
        rows = store.cells(None if all_runs or latest is None else latest["id"])
    finally:
        store.close()
    records = [{**{c: r[c] for c in ID_COLUMNS}, **{m: r["metrics"].get(m) for m in METRIC_COLUMNS},
                **robustness_fields(r["robustness"]),
                **{c: r[c] for c in PROVENANCE_COLUMNS if c != "timed_on"},
                "timed_on": json.dumps(r["timed_on"], sort_keys=True) if r["timed_on"] else ""} for r in rows]
    frame = pd.DataFrame.from_records(records, columns=[*ID_COLUMNS, *METRIC_COLUMNS, *ROBUSTNESS_COLUMNS,
                                                        *PROVENANCE_COLUMNS])
    return frame.sort_values(["scene", "method", "params", "repeat"], kind="stable").reset_index(drop=True)


def subset_note(directory: str | Path) -> str:
    """What the latest run covers when it is a subset of its matrix (``--only``), or ''."""
    store = Store(directory, readonly=True)
    try:
        latest = store.latest_run()
    finally:
        store.close()
    subset = (latest or {}).get("environment", {}).get("subset")
    if not subset:
        return ""
    return (f"a subset: the latest run selected {subset['cells']} of the matrix's {subset['matrix_cells']} cells "
            f"with --only {subset['only']!r}; run the matrix without --only to cover it all")


def export(directory: str | Path, csv: str | Path | None = None, parquet: str | Path | None = None,
           all_runs: bool = False) -> pd.DataFrame:
    """Write one row per cell of the store to ``csv`` and/or ``parquet``; each file written beside itself and
    renamed over, so a full disk leaves no truncated file (an :class:`OutputError` names it)."""
    frame = cells_frame(directory, all_runs)
    for path, write in ((csv, lambda p: frame.to_csv(p, index=False)),  # shortest repr: float64s read back exact
                        (parquet, lambda p: frame.to_parquet(p, index=False))):
        if not path:
            continue
        with writing("the export", path, "the store is unchanged and no partial file is left"):
            write_atomically(path, write)
    return frame


def _shown_message(message: str, width: int = 70) -> str:
    """A cell's message cut to ``width``; one raised in a plugin's own code keeps its file:line whole (the
    exception's text is what gets cut)."""
    head, marker, where = message.partition(" | in plugin code at ")
    if not marker:
        return message[:width]
    return f"{head[:max(48, width - len(where) - 4)]} at {where}"


def summary_table(frame: pd.DataFrame) -> str:
    """A terminal table per scene (a scene family's instances pooled: medians over them): median over
    repeats of the main metrics, failures by status."""
    lines = []
    frame = frame.assign(family=frame.scene.map(family_of))
    for scene, group in frame.groupby("family", sort=True):
        instances = group.scene.nunique()
        lines.append(f"\n{scene}" + (f" ({instances} instances, medians over them)" if instances > 1 else ""))
        lines.append(f"  {'method':<34} {'status':<8} {'max err mm':>11} {'min clear mm':>13} {'collided':>10} "
                     f"{'vel fluct':>10} {'median step us':>15}")
        for (method, params), cells in group.groupby(["method", "params"], sort=True):
            label = cell_label(method, params)
            ok = cells[cells.status == "ok"]
            if ok.empty:
                lines.append(f"  {label[:34]:<34} {cells.status.iloc[0]:<8} {_shown_message(cells.message.iloc[0])}")
                continue
            status = "ok" if len(ok) == len(cells) else f"{len(ok)}/{len(cells)}"
            med = ok[list(METRIC_COLUMNS)].median(numeric_only=True)
            collided = int((ok.collisions > 0).sum())  # cells with a sample in contact (negative clearance)
            lines.append(f"  {label[:34]:<34} {status:<8} {med.max_tracking_error_m * 1e3:>11.3g} "
                         f"{med.min_clearance_m * 1e3:>13.4g} {f'{collided}/{len(ok)}':>10} "
                         f"{med.velocity_fluctuation:>10.3g} {med.median_step_s * 1e6:>15.1f}")
    return "\n".join(lines)
