"""The results explorer (``redbench explore``), in a real headless Chromium: the page loads without
console errors (from a file and from a local HTTP server), filters, opens a cell's plots with the
stored numbers, flags a planted regression in the comparison view and shows a ``<script>`` payload
as text. The numbers are checked against the store read by Python, not against the page's own."""

import base64
import functools
import http.server
import json
import shutil
import sqlite3
import threading

import numpy as np
import pytest

from redbench.analysis.store_optima import store_optima
from redbench.cli import main
from redbench.reporting.explorer.payload import series_payload
from redbench.reporting.explorer.site import build_site, script_data
from redbench.reporting.report import build_report
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from redbench.running.store import Store
from tests.browser import browser, open_page, wait_ready
from tests.synthetic import plant_regression

MATRIX = """
name = "explore"
timing_repeats = 0
[[groups]]
scenes = ["paper-s1", "paper-s2"]
methods = ["stepwise", "gpm"]
[[groups]]
scenes = ["planar3r-near-path:4"]
methods = ["stepwise", "gpm"]
series = 2
"""
PAYLOAD = "<script>window.pwned = 1</script><img src=x onerror=\"window.pwned = 2\">"


@pytest.fixture(scope="module")
def sites(tmp_path_factory):
    """A store run from a small matrix (two paper scenes, four family instances); B: a copy with one
    metric made worse by half and a method renamed to a script payload; a site of B against A."""
    root = tmp_path_factory.mktemp("explore")
    (root / "m.toml").write_text(MATRIX)
    a, b = root / "a", root / "b"
    run_matrix(load_matrix(root / "m.toml"), a, progress=False)
    shutil.copytree(a, b)
    plant_regression(b, "paper-s2", "gpm", "max_tracking_error_m", 1.5)
    with sqlite3.connect(b / "results.sqlite") as conn:
        conn.execute("UPDATE cells SET method = ?, message = ? WHERE scene = 'planar3r-near-path#3' AND "
                     "method = 'gpm'", (PAYLOAD, PAYLOAD))
    store_optima(b)  # the best achievable of paper-s1 and paper-s2, drawn beside the cells' series
    build_report(b)
    index, built = build_site(b, root / "site", baseline=a)
    return {"a": a, "b": b, "index": index, "built": built, "root": root}


@pytest.fixture(scope="module")
def chromium():
    with browser() as opened:
        yield opened


def stored_cells(directory) -> list[dict]:
    store = Store(directory, readonly=True)
    try:
        return store.cells(store.latest_run()["id"])
    finally:
        store.close()


def test_the_page_loads_without_console_errors_from_a_file_and_over_http(sites, chromium):
    url = sites["index"].as_uri()
    for view in ("", "#groups/planar3r-near-path", "#compare", "#cell/0"):
        page, messages = open_page(chromium, url + view)
        page.wait_for_timeout(300)  # Vega's warnings come as its views render
        assert messages.errors() == [] and messages.warnings() == [], view
        page.close()
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(sites["index"].parent))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        page, messages = open_page(chromium, f"http://127.0.0.1:{server.server_port}/index.html#cell/1")
        assert page.locator("#plot-distance canvas").count() == 1
        assert messages.errors() == []
        page.close()
    finally:
        server.shutdown()
    assert sites["built"]["cells"] == len(stored_cells(sites["b"])) == 12


def test_filtering_to_one_method_shows_only_its_rows(sites, chromium):
    page, messages = open_page(chromium, sites["index"].as_uri())
    assert page.locator("#cells-table tbody tr").count() == 12
    page.select_option("#filter-method", "gpm")
    rows = page.locator("#cells-table tbody tr")
    methods = rows.evaluate_all("rows => rows.map(r => r.children[1].textContent)")
    expected = [c for c in stored_cells(sites["b"]) if c["method"] == "gpm"]
    assert methods == ["gpm"] * len(expected) and len(expected) == 5
    page.select_option("#filter-group", "planar3r-near-path")
    assert page.locator("#cells-table tbody tr").count() == 3
    assert page.locator("#cells-count").text_content().startswith("3 of 12 cells")
    page.click("#cells-table th[data-column='max_tracking_error_m']")  # sort ascending, then descending
    page.click("#cells-table th[data-column='max_tracking_error_m']")
    shown = [float(v) for v in rows.evaluate_all(
        "rows => rows.map(r => r.querySelector(\"td[data-value]\").getAttribute('data-value'))")]
    assert shown == sorted(shown, reverse=True)
    assert messages.errors() == []


def test_clicking_a_cell_opens_its_plots_with_the_stored_numbers(sites, chromium):
    page, messages = open_page(chromium, sites["index"].as_uri())
    page.select_option("#filter-method", "stepwise")
    page.fill("#filter-text", "paper-s1")
    row = page.locator("#cells-table tbody tr")
    assert row.count() == 1
    cell_id = row.get_attribute("data-id")
    row.click()
    wait_ready(page, f"cell/{cell_id}")
    cell = next(c for c in stored_cells(sites["b"]) if c["scene"] == "paper-s1" and c["method"] == "stepwise")
    store = Store(sites["b"], readonly=True)
    series = store.series(cell["key"])
    store.close()
    assert page.locator("[data-fact='key']").text_content() == cell["key"]
    for name in ("max_tracking_error_m", "min_clearance_m", "velocity_fluctuation"):
        shown = page.locator(f"#cell-metrics tr[data-metric='{name}'] td[data-value]").get_attribute("data-value")
        assert float(shown) == cell["metrics"][name]

    def plotted(plot: str, **where) -> list[dict]:
        return page.evaluate("([plot, where]) => window.explorer.views[plot].data('values')"
                             ".filter(r => Object.entries(where).every(([k, v]) => r[k] === v))"
                             ".map(r => ({...r}))", [plot, where])

    d_min = plotted("distance", quantity="d_min")
    # lengths are plotted in mm and step times in µs; each record keeps the stored SI value exactly ("stored")
    assert [r["t"] for r in d_min] == list(series.t) and [r["stored"] for r in d_min] == list(series.d_min)
    np.testing.assert_allclose([r["value"] for r in d_min], series.d_min * 1e3, rtol=1e-15, atol=0)
    assert [r["stored"] for r in plotted("distance", quantity="clearance")] == list(series.clearance)
    assert [r["value"] for r in plotted("joints", joint="q2")] == list(series.q[:, 1])
    error = np.linalg.norm(series.end_point - series.target, axis=1)
    np.testing.assert_allclose([r["stored"] for r in plotted("error")], error, rtol=1e-15, atol=0)
    np.testing.assert_allclose([r["value"] for r in plotted("error")], error * 1e3, rtol=1e-15, atol=0)
    assert page.evaluate("window.explorer.views.error.scale('y').type") == "log"  # errors span decades
    velocity = np.diff(series.q[:, 0]) / np.diff(series.t)
    np.testing.assert_allclose([r["value"] for r in plotted("velocities", joint="q1")], velocity, rtol=1e-12)
    assert [r["stored"] for r in plotted("steps")] == list(series.step_s[1:])
    # the 3R's only published limit is its URDF's 10 rad/s: speed over limit, max over joints, at every sample
    speed = np.max(np.abs(np.diff(series.q, axis=0) / np.diff(series.t)[:, None]) / 10.0, axis=1)
    np.testing.assert_allclose([r["value"] for r in plotted("limits", quantity="speed / limit")], speed, rtol=1e-12)
    assert plotted("limits", quantity="acceleration / limit") == []  # not available: no acceleration limit
    assert max(speed) == pytest.approx(cell["metrics"]["speed_limit_ratio"], rel=1e-12)
    store = Store(sites["b"], readonly=True)
    optima = {o["objective"]: o for o in store.optima() if o["scene"] == "paper-s1"}
    store.close()
    best = plotted("distance", quantity="best achievable clearance")
    assert [r["stored"] for r in best] == list(optima["max_min_clearance"]["clearance"])
    assert [r["t"] for r in best] == list(series.t)
    assert [r["value"] for r in plotted("criterion", quantity="least-criterion optimum H_v")] == list(
        optima["least_criterion"]["h"])
    assert [r["value"] for r in plotted("criterion", quantity="H_v")] == list(series.h)
    rules = page.evaluate("window.explorer.views.distance.data('rules').map(r => ({...r}))")
    assert sorted(r["stored"] for r in rules) == pytest.approx([0.04, 0.045])  # r = 40 mm, λ = 45 mm (paper-s1)
    assert sorted(r["value"] for r in rules) == pytest.approx([40.0, 45.0])  # drawn in mm
    assert messages.errors() == []


def test_two_methods_side_by_side_plot_both_stored_series(sites, chromium):
    cells = {c["method"]: c for c in stored_cells(sites["b"]) if c["scene"] == "paper-s1"}
    page, messages = open_page(chromium, sites["index"].as_uri())
    ids = page.evaluate("""() => { const D = window.REDBENCH, c = (n) => D.columns.indexOf(n);
        return Object.fromEntries(D.rows.filter(r => r[c('scene')] === 'paper-s1')
                                        .map(r => [r[c('method')], r[0]])); }""")
    page.goto(sites["index"].as_uri() + f"#cell/{ids['stepwise']}")
    wait_ready(page, f"cell/{ids['stepwise']}")
    page.select_option("#cell-other", str(ids["gpm"]))
    wait_ready(page, f"cell/{ids['stepwise']}/vs/{ids['gpm']}")
    store = Store(sites["b"], readonly=True)
    try:
        for tag, method in (("A: stepwise {}", "stepwise"), ("B: gpm {}", "gpm")):
            d_min = page.evaluate("([tag]) => window.explorer.views.distance.data('values')"
                                  ".filter(r => r.cell === tag && r.quantity === 'd_min').map(r => r.stored)", [tag])
            assert d_min == list(store.series(cells[method]["key"]).d_min)
            shown = page.locator(f"#cell-metrics tr[data-metric='max_tracking_error_m'] td[data-cell='{tag[0]}']")
            assert float(shown.get_attribute("data-value")) == cells[method]["metrics"]["max_tracking_error_m"]
    finally:
        store.close()
    assert messages.errors() == []


def test_the_comparison_view_flags_the_planted_regression(sites, chromium):
    page, messages = open_page(chromium, sites["index"].as_uri() + "#compare")
    flagged = page.locator("#compare-regressions tbody tr.regression")
    assert flagged.count() == 1
    texts = flagged.locator("td").all_text_contents()
    assert texts[0] == "paper-s2/gpm#0" and texts[1] == "max_tracking_error_m" and texts[5] == "REGRESSION"
    assert "1 regression(s) beyond 5%" in page.locator("#compare-summary").text_content()
    flagged.click()  # opens the cell of B, with the planted figure
    wait_ready(page, f"cell/{flagged.get_attribute('data-id')}")
    cell = next(c for c in stored_cells(sites["b"]) if c["scene"] == "paper-s2" and c["method"] == "gpm")
    assert page.locator("[data-fact='key']").text_content() == cell["key"]
    planted = page.locator("#cell-metrics tr[data-metric='max_tracking_error_m'] td[data-value]"
                           ).get_attribute("data-value")
    assert float(planted) == cell["metrics"]["max_tracking_error_m"]
    page.go_back()
    wait_ready(page, "compare")
    only = page.locator("#compare-only li").all_text_contents()
    assert "only in A: planar3r-near-path#3/gpm#0" in only and f"only in B: planar3r-near-path#3/{PAYLOAD}#0" in only
    assert messages.errors() == []


def test_a_cell_beside_itself_in_the_baseline_run(sites, chromium):
    """Two runs side by side: the planted cell of B with the same cell of A, both series plotted and
    the metrics of each store in its column."""
    cell = {name: next(c for c in stored_cells(sites[name]) if c["scene"] == "paper-s2" and c["method"] == "gpm")
            for name in ("a", "b")}
    page, messages = open_page(chromium, sites["index"].as_uri())
    cell_id = page.evaluate("""() => { const D = window.REDBENCH, c = (n) => D.columns.indexOf(n);
        return D.rows.find(r => r[c('scene')] === 'paper-s2' && r[c('method')] === 'gpm')[0]; }""")
    page.goto(sites["index"].as_uri() + f"#cell/{cell_id}")
    wait_ready(page, f"cell/{cell_id}")
    page.select_option("#cell-other", "baseline")
    wait_ready(page, f"cell/{cell_id}/vs/baseline")
    for tag, name in (("A (baseline)", "a"), ("B (this store)", "b")):
        shown = page.locator(f"#cell-metrics tr[data-metric='max_tracking_error_m'] td[data-cell='{tag[0]}']")
        assert float(shown.get_attribute("data-value")) == cell[name]["metrics"]["max_tracking_error_m"]
        assert page.locator(f"#cell-facts td[data-fact='key'][data-cell='{tag[0]}']").text_content() == \
            cell[name]["key"]
        store = Store(sites[name], readonly=True)
        stored = store.series(cell[name]["key"])
        store.close()
        d_min = page.evaluate("([tag]) => window.explorer.views.distance.data('values')"
                              ".filter(r => r.cell === tag && r.quantity === 'd_min').map(r => r.stored)", [tag])
        assert d_min == list(stored.d_min)
    assert messages.errors() == []


def test_a_script_payload_in_a_method_name_renders_as_text(sites, chromium):
    text = (sites["index"].parent / "data" / "cells.js").read_text()
    assert "<script" not in text and "\\u003cscript>" in text
    page, messages = open_page(chromium, sites["index"].as_uri())
    page.select_option("#filter-method", PAYLOAD)
    row = page.locator("#cells-table tbody tr")
    assert row.count() == 1 and row.locator("td").nth(1).text_content() == PAYLOAD
    row.click()
    wait_ready(page, f"cell/{row.get_attribute('data-id')}")
    assert page.locator("[data-fact='method']").text_content() == PAYLOAD
    assert page.locator("[data-fact='message']").text_content() == PAYLOAD
    assert PAYLOAD in page.locator("#cell-title").text_content()
    assert page.evaluate("window.pwned") is None
    assert page.locator("main img, main script").count() == 0
    page.goto(sites["index"].as_uri() + "#compare")
    wait_ready(page, "compare")
    assert page.evaluate("window.pwned") is None
    assert messages.errors() == []


def test_series_files_hold_the_stored_floats_bit_for_bit(sites):
    cell = next(c for c in stored_cells(sites["b"]) if c["scene"] == "paper-s2" and c["method"] == "stepwise")
    store = Store(sites["b"], readonly=True)
    series = store.series(cell["key"])
    store.close()
    payload = series_payload(series)
    decoded = np.frombuffer(base64.b64decode(payload["d_min"]), dtype="<f8")
    assert decoded.tobytes() == series.d_min.astype("<f8").tobytes()
    assert script_data("X", {"s": "</script>"}) == 'window.X = {"s":"\\u003c/script>"};\n'
    with pytest.raises(ValueError):
        script_data("X", {"v": float("nan")})


def test_rebuilding_replaces_the_site_and_refuses_a_foreign_folder(sites, tmp_path, capsys):
    out = tmp_path / "site"
    build_site(sites["a"], out)
    stale = out / "data" / "series" / "999.js"
    stale.write_text("stale")
    assert main(["explore", str(sites["a"]), "--out", str(out)]) == 0
    assert not stale.exists() and (out / "data" / "series" / "0.js").is_file()
    assert "regression" not in capsys.readouterr().out
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    assert main(["explore", str(sites["a"]), "--out", str(foreign)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is not an explorer site" in err
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    assert main(["explore", str(tmp_path / "nowhere")]) == 2
    assert "no results store" in capsys.readouterr().err


def test_the_report_links_to_the_explorer_where_both_exist(sites, tmp_path):
    c = tmp_path / "c"
    shutil.copytree(sites["a"], c)
    md, html = build_report(c)
    assert "explore/index.html" not in md.read_text()
    build_site(c)
    md, html = build_report(c)
    assert "](explore/index.html)" in md.read_text() and "href='explore/index.html'" in html.read_text()
    index, _ = build_site(c)
    data = (index.parent / "data" / "cells.js").read_text()
    assert json.loads(data.split("=", 1)[1].rstrip().rstrip(";"))["links"]["report"] == "../report.html"


def test_a_familys_paired_differences_are_the_stored_values_paired_by_instance(sites, chromium):
    """The families view's paired plot: per instance stepwise's min clearance minus each other method's, as
    Python pairs the stored cells (both ok, one repeat each here)."""
    page, messages = open_page(chromium, sites["index"].as_uri() + "#groups/planar3r-near-path")
    page.select_option("#group-metric", "min_clearance_m")
    wait_ready(page, "groups/planar3r-near-path")
    page.wait_for_function("() => window.explorer.paired !== undefined && window.explorer.views.paired")
    paired = page.evaluate("window.explorer.paired")
    cells = [c for c in stored_cells(sites["b"])
             if c["scene"].startswith("planar3r-near-path#") and c["status"] == "ok"]
    reference = {c["scene"]: c["metrics"]["min_clearance_m"] for c in cells if c["method"] == "stepwise"}
    expected = sorted((c["scene"], reference[c["scene"]] - c["metrics"]["min_clearance_m"]) for c in cells
                      if c["method"] != "stepwise" and c["scene"] in reference)
    assert paired["reference"] == "stepwise"
    assert sorted((p["scene"], p["stored"]) for p in paired["pairs"]) == expected and len(expected) == 4
    assert messages.errors() == []
