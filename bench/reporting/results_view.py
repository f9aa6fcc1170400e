"""Read-only access to a results store for reports: the latest run's cells and their series."""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path

import pandas as pd

from redbench.errors import RedbenchError
from redbench.running.export import cell_label
from redbench.running.metrics import METRIC_COLUMNS, Series
from redbench.running.store import Store


class ResultsView:
    """Cells of the store's latest run (one row each, metrics as columns) and series by key."""

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        if not (self.directory / "results.sqlite").is_file():
            raise RedbenchError(f"no results store at {self.directory / 'results.sqlite'}")
        self.store = Store(self.directory, readonly=True)
        self.run = self.store.latest_run()
        if self.run is None:
            raise RedbenchError(f"{self.directory / 'results.sqlite'} holds no run")
        self._series: dict[str, Series | None] = {}

    def close(self) -> None:
        self.store.close()

    @cached_property
    def cells(self) -> pd.DataFrame:
        rows = self.store.cells(self.run["id"])
        records = []
        for r in rows:
            rec = {k: r[k] for k in ("key", "run_id", "scene", "method", "params", "repeat", "status", "message",
                                     "resolved_params", "method_origin")}
            rec["diagnostics"] = json.loads(r["diagnostics"]) if r["diagnostics"] else {}
            rec["timed_on"] = r["timed_on"]
            rec["param_dict"] = json.loads(r["params"])
            rec["label"] = cell_label(r["method"], r["params"])
            rec.update({m: r["metrics"].get(m) for m in METRIC_COLUMNS})
            probe = r.get("robustness") or {}  # the perturbation probe (running.robustness)
            rec["knife_edge"], rec["probe_max_dq"] = probe.get("knife_edge"), probe.get("max_dq")
            records.append(rec)
        return pd.DataFrame.from_records(records)

    def find(self, scene: str, method: str, **params) -> pd.DataFrame:
        """The cells of ``scene`` × ``method`` whose parameters equal ``params`` exactly."""
        c = self.cells
        if c.empty:
            return c
        mask = (c.scene == scene) & (c.method == method) & c.param_dict.apply(lambda p: p == params)
        return c[mask]

    def ok_cell(self, scene: str, method: str, **params) -> pd.Series | None:
        """The first ok cell (lowest repeat) of a kind, or None."""
        found = self.find(scene, method, **params)
        found = found[found.status == "ok"] if not found.empty else found
        return None if found.empty else found.sort_values("repeat").iloc[0]

    def producing_runs(self) -> list[dict]:
        """The runs that produced the latest run's cells (a rerun of 0 cells produced none of them), oldest
        first, each with ``cells``: how many of them it produced."""
        c = self.cells
        counts = c.run_id.value_counts() if not c.empty else {}
        runs = ((self.store.run(int(run_id)), int(n)) for run_id, n in sorted(dict(counts).items()))
        return [{**run, "cells": n} for run, n in runs if run is not None]

    def series(self, key: str) -> Series | None:
        if key not in self._series:
            self._series[key] = self.store.series(key)
        return self._series[key]
