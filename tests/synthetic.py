"""Synthetic stores for report tests: cells with chosen metrics and series, no method run."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from redbench.running.cell import CellResult
from redbench.running.matrix import Cell, cell_key
from redbench.running.metrics import Series, compute_metrics
from redbench.running.store import Store


@dataclass
class FakeMatrix:
    name: str = "synthetic"
    path: Path = Path("synthetic.toml")


ENV = {"cpu": "test CPU", "cpus": 2, "python": "3.11", "libraries": {"pin": "4.1.0"}, "blas": [],
       "git_commit": "abc", "git_dirty": False, "code_version": "test"}


def make_series(q: np.ndarray, h: np.ndarray | None = None, error: float = 0.0, dt: float = 0.1) -> Series:
    n = len(q)
    t = np.arange(n) * dt
    target = np.zeros((n, 3))
    end = target + np.array([error, 0.0, 0.0]) * np.arange(n)[:, None] / max(1, n - 1)
    return Series(t=t, q=np.asarray(q, float), target=target, end_point=end, d_min=np.full(n, 0.04),
                  clearance=np.full(n, 0.01), h=np.zeros(n) if h is None else np.asarray(h, float),
                  contacts=np.zeros(n), step_s=np.full(n, 1e-4))


def write_store(directory, cells: list[tuple[str, str, dict, Series | None, str]], *, keep_series: bool = True,
                diagnostics: dict | None = None, resolved: dict | None = None, timed_on: dict | None = None,
                origin: str = "", environment: dict | None = None) -> Path:
    """cells: (scene, method, params, series or None, status). ``keep_series`` False stores the metrics
    only (as a matrix's ``series = N`` does past N); ``diagnostics``, ``resolved`` and ``timed_on`` map
    (scene, method) to the method's own counters, every parameter value used and where it was timed;
    ``origin`` is every method's origin; ``environment`` adds to the run's environment."""
    store = Store(directory)
    diagnostics, resolved, timed_on = diagnostics or {}, resolved or {}, timed_on or {}
    built = [Cell(scene, scene, method, params, 0, 0, cell_key(scene.encode(), method, params, 0, "test"),
                  resolved_params=resolved.get((scene, method), {}), keep_series=keep_series, method_origin=origin)
             for scene, method, params, _, _ in cells]
    run_id = store.start_run(FakeMatrix(), {**ENV, **(environment or {})}, tuple(built))
    for cell, (scene, method, _, series, status) in zip(built, cells):
        metrics = compute_metrics(series) if series is not None else None
        store.write(run_id, cell, CellResult(cell.key, status, "" if status == "ok" else "synthetic failure",
                                             metrics, series, 0.0, diagnostics.get((scene, method)),
                                             timed_on.get((scene, method))), "test")
    store.close()
    return Path(directory)


def plant_regression(directory, scene: str, method: str, metric: str, factor: float) -> None:
    """Multiply one stored metric of the latest run's cell ``scene`` × ``method`` by ``factor`` (a
    regression planted in a copy of a store, for comparisons to find)."""
    import json
    import sqlite3

    with sqlite3.connect(Path(directory) / "results.sqlite") as conn:
        key, metrics = conn.execute(
            "SELECT key, metrics FROM cells WHERE scene = ? AND method = ? AND key IN (SELECT key FROM run_cells "
            "WHERE run_id = (SELECT MAX(id) FROM runs))", (scene, method)).fetchone()
        planted = json.loads(metrics)
        planted[metric] *= factor
        conn.execute("UPDATE cells SET metrics = ? WHERE key = ?", (json.dumps(planted), key))
    conn.close()


def claims_of(directory) -> dict:
    """The paper's claims evaluated on a store, by claim number ("1" … "7b")."""
    from redbench.reporting.claims import evaluate_claims
    from redbench.reporting.results_view import ResultsView

    view = ResultsView(directory)
    try:
        return {c.number: c for c in evaluate_claims(view)}
    finally:
        view.close()


def write_perf(directory, cpu_us: dict[str, tuple[float, float]], *, code_version: str = "test",
               scene: str = "paper-timing", samples: int = 201, rounds: int = 3,
               per_round: dict[str, list[float]] | None = None) -> None:
    """A ``perf.json`` beside a store, as ``redbench perf --json`` writes it: per method ``(method µs, floor µs)``
    thread-CPU medians (wall the same), each round's median the same unless ``per_round`` gives a method's, the
    ratios computed here by hand."""
    import json
    from pathlib import Path

    def timed(us: float, rounds_us: list[float] | None = None) -> dict:
        return {"median_us": us, "p90_us": us, "steps": (samples - 1) * rounds, "cpu_median_us": us,
                "round_cpu_medians_us": rounds_us or [us] * rounds}

    methods = {m: timed(a, (per_round or {}).get(m)) for m, (a, _) in cpu_us.items()}
    floors = {m: timed(b) for m, (_, b) in cpu_us.items()}
    ratios = {}
    for m, (a, b) in cpu_us.items():
        ratios[f"{m} / floor"] = ratios[f"{m} / floor (cpu)"] = a / b
    scenes = [{"scene": scene, "samples": samples, "pairs": 3, "methods": methods, "floors": floors,
               "floor_notes": {}, "ratios": ratios, "harness_us_per_sample": 0.0, "store_us_per_sample": 0.0}]
    Path(directory, "perf.json").write_text(json.dumps({"code_version": code_version, "rounds": rounds,
                                                        "scenes": scenes}))
