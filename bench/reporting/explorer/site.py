"""Write the explorer site for a store: ``redbench explore DIR [--out SITE] [--baseline A]``.

Layout of ``SITE`` (default ``DIR/explore``)::

    index.html            the page (static: every stored string reaches it as data, set as text)
    assets/               explorer.js, explorer.css, vega.js (Vega, Vega-Lite and Vega-Embed), replay.js (the 3-D
                          replay), three.js (three.js, vendored by scripts/vendor-three) and its licence
    data/cells.js         window.REDBENCH = {...}: run facts, the cell table, summaries per group
    data/compare.js       window.REDBENCH_COMPARE = {...} or null (``--baseline`` not given)
    data/series/<id>.js   REDBENCH_SERIES("series/<id>", {series}): one cell's stored series, loaded when opened
    data/baseline/<id>.js REDBENCH_SERIES("baseline/<id>", {cell, series}): with ``--baseline``, the
                          baseline store's cell matched to cell <id> (its metrics, and its series or null)
    data/visual/<id>.js   REDBENCH_SERIES("visual/<id>", {...}): a robot's visual meshes (``replay_meshes``),
                          loaded when a replay of one of its scenes opens

Data files are JavaScript, not JSON fetched by the page: a browser reads a ``<script src>`` from a
``file://`` page, where ``fetch`` is refused. The site is built in a new folder next to ``SITE`` and
swapped in whole, so a page never mixes files of two builds (no stale series).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from importlib import resources
from pathlib import Path

from redbench.errors import RedbenchError
from redbench.reporting.explorer.payload import baseline_cells, cells_payload, comparison_payload, series_payload
from redbench.reporting.explorer.replay_meshes import VisualMeshes
from redbench.reporting.results_view import ResultsView
from redbench.running.store import Store

# three.js and its licence: vendored by scripts/vendor-three (its version in three.js's first line)
ASSETS = ("index.html", "explorer.js", "explorer.css", "replay.js", "three.js", "three-LICENSE.txt")
MARKER = "data/cells.js"  # a folder with this file is a site this command may replace


def script_json(value) -> str:
    """``value`` as JSON for a script, with ``<`` written ``\\u003c`` (a ``</script>`` in a stored string
    can never end a script element) and no NaN/Infinity (not JSON: ``ValueError``)."""
    return json.dumps(value, ensure_ascii=True, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")


def script_data(variable: str, value) -> str:
    """``window.<variable> = <JSON>;`` (see :func:`script_json`)."""
    return f"window.{variable} = {script_json(value)};\n"


def vega_bundle() -> str:
    """Vega, Vega-Lite and Vega-Embed in one classic script (globals ``vega``, ``vegaLite``,
    ``vegaEmbed``), from the vl-convert package: no network when the site is built or viewed."""
    import vl_convert

    return vl_convert.javascript_bundle()


def _write_series(build: Path, name: str, value: dict) -> None:
    """``data/<name>.js``: ``REDBENCH_SERIES("<name>", <JSON>);`` (see :func:`script_json`)."""
    (build / "data" / f"{name}.js").write_text(f"REDBENCH_SERIES({json.dumps(name)}, {script_json(value)});\n")


def _check_target(out: Path) -> None:
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / MARKER).is_file())):
        raise RedbenchError(f"{out} exists and is not an explorer site (no {MARKER}); give --out a new folder "
                            f"or an earlier site")


def build_site(directory: str | Path, out: str | Path | None = None, baseline: str | Path | None = None,
               threshold: float = 0.05) -> tuple[Path, dict]:
    """Build the site of the store in ``directory`` into ``out``; returns the path of ``index.html``
    and figures of the build (cells, series files, bytes)."""
    directory = Path(directory)
    out = Path(out) if out else directory / "explore"
    _check_target(out)
    view = ResultsView(directory)
    before = None
    try:
        visuals = VisualMeshes()
        payload, with_series = cells_payload(view, visuals)
        report = directory / "report.html"
        payload["links"] = {"report": os.path.relpath(report, out) if report.is_file() else None}
        compare = comparison_payload(Path(baseline), directory, threshold) if baseline else None
        before = Store(baseline, readonly=True) if baseline else None
        matched = baseline_cells(before, payload["rows"]) if before else []
        payload["baseline"] = [cell_id for cell_id, _ in matched]
        out.parent.mkdir(parents=True, exist_ok=True)
        build = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
        try:
            (build / "assets").mkdir()
            (build / "data" / "series").mkdir(parents=True)
            (build / "data" / "baseline").mkdir()
            (build / "data" / "visual").mkdir()
            folder = resources.files("redbench.reporting.explorer") / "assets"
            for name in ASSETS:
                target = build / (name if name == "index.html" else f"assets/{name}")
                target.write_bytes((folder / name).read_bytes())
            (build / "assets" / "vega.js").write_text(vega_bundle())
            (build / "data" / "cells.js").write_text(script_data("REDBENCH", payload))
            (build / "data" / "compare.js").write_text(script_data("REDBENCH_COMPARE", compare))
            for file_id, meshes in visuals.files.items():
                _write_series(build, f"visual/{file_id}", meshes)
            for cell_id, key in with_series:
                _write_series(build, f"series/{cell_id}", {"series": series_payload(view.store.series(key))})
            for cell_id, cell in matched:
                series = before.series(cell["key"])
                _write_series(build, f"baseline/{cell_id}",
                              {"cell": cell, "series": None if series is None else series_payload(series)})
            if out.exists():
                shutil.rmtree(out)
            os.replace(build, out)
        except BaseException:
            shutil.rmtree(build, ignore_errors=True)
            raise
    finally:
        view.close()
        if before:
            before.close()
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return out / "index.html", {"cells": len(payload["rows"]), "series": len(with_series), "bytes": size,
                                "regressions": len(compare["regressions"]) if compare else None}
