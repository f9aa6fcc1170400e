"""The explorer's 3-D replay in a real headless Chromium (WebGL by SwiftShader): the canvas draws, the link
placements the scene graph holds at three slider positions equal Pinocchio's forward kinematics of the stored
configurations, the visual meshes sit where the model file's own model puts them, a second cell is drawn beside
the first, the plots' cursors follow the slider, no console errors, and without WebGL a message with the plots
unaffected; metrics in the units a reader expects."""

import example_robot_data
import numpy as np
import pinocchio as pin
import pytest

from redbench.problem.catalog import load_problem
from redbench.reporting.explorer.site import build_site
from redbench.robots.visual import visual_model
from redbench.running.matrix import load_matrix
from redbench.running.runner import run_matrix
from redbench.running.store import Store
from tests.browser import browser, open_page, wait_ready

MATRIX = """
name = "replay"
timing_repeats = 0
[[groups]]
scenes = ["panda-pose", "paper-s1", "ur5-rail-window"]
methods = ["stepwise", "gpm"]
"""


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    root = tmp_path_factory.mktemp("replay")
    (root / "m.toml").write_text(MATRIX)
    run_matrix(load_matrix(root / "m.toml"), root / "store", progress=False)
    index, _ = build_site(root / "store", root / "site")
    store = Store(root / "store", readonly=True)
    cells = {(c["scene"], c["method"]): c for c in store.cells(store.latest_run()["id"])}
    series = {k: store.series(c["key"]) for k, c in cells.items()}
    store.close()
    return {"index": index, "series": series}


@pytest.fixture(scope="module")
def chromium():
    with browser() as opened:
        yield opened


def _cell_id(page, scene: str, method: str) -> int:
    return page.evaluate("([scene, method]) => { const D = window.REDBENCH, c = D.columns; "
                         "return D.rows.find((r) => r[c.indexOf('scene')] === scene && "
                         "r[c.indexOf('method')] === method)[0]; }", [scene, method])


def _open_cell(chromium, index, scene, method, other=None):
    page, messages = open_page(chromium, index.as_uri())
    first = _cell_id(page, scene, method)
    route = f"cell/{first}" + (f"/vs/{_cell_id(page, scene, other)}" if other else "")
    page.evaluate(f"location.hash = '#{route}'")
    wait_ready(page, route)
    page.wait_for_function("() => window.redbenchReplay.current !== null", timeout=30000)
    return page, messages


def _pinocchio_placements(problem, q: np.ndarray) -> dict[str, np.ndarray]:
    """World placements (4 × 4) of the robot's geometries at q by Pinocchio itself."""
    geometry = problem.distance_model.geometry
    data, geom_data = problem.robot.model.createData(), pin.GeometryData(geometry)
    pin.updateGeometryPlacements(problem.robot.model, data, geometry, geom_data, q)
    return {g.name: geom_data.oMg[i].homogeneous for i, g in enumerate(geometry.geometryObjects)
            if g.parentJoint != 0}


def _drawn_at(page, k: int, layer: str = "collision") -> list[dict]:
    """The slider moved to sample k; the world placements of cell A's robot geometries of ``layer``
    (collision or visual) as the scene graph holds them."""
    page.fill("#replay-slider", str(k))
    page.dispatch_event("#replay-slider", "input")
    return page.evaluate(f"window.redbenchReplay.current.placements(0, '{layer}')")


def _worst(drawn: list[dict], expected: dict[str, np.ndarray]) -> float:
    """The largest entry-wise difference of the drawn placements from the expected ones (same names)."""
    assert {d["name"] for d in drawn} == set(expected)
    return max(float(np.max(np.abs(np.array(d["matrix"]).reshape(4, 4) - expected[d["name"]]))) for d in drawn)


@pytest.mark.parametrize("scene", ["panda-pose", "paper-s1", "ur5-rail-window"])
def test_the_drawn_links_are_pinocchios_fk_of_the_stored_configurations(site, chromium, scene):
    page, messages = _open_cell(chromium, site["index"], scene, "stepwise")
    problem = load_problem(scene)
    q = site["series"][(scene, "stepwise")].q
    samples = page.evaluate("window.redbenchReplay.current.samples")
    assert samples == len(q)
    worst = 0.0
    for k in (0, samples // 2, samples - 1):
        worst = max(worst, _worst(_drawn_at(page, k), _pinocchio_placements(problem, q[k])))
        assert page.evaluate("window.explorer.cursor.k") == k  # the plots' cursors moved with the slider
        t = page.evaluate("window.explorer.cursor.t")
        assert t == pytest.approx(float(site["series"][(scene, "stepwise")].t[k]), abs=0)
    assert worst < 1e-9
    # the canvas is drawn: far from one colour
    pixels = page.evaluate("""() => { const c = document.getElementById('replay-canvas');
        const g = document.createElement('canvas'); g.width = c.width; g.height = c.height;
        const x = g.getContext('2d'); x.drawImage(c, 0, 0);
        const d = x.getImageData(0, 0, c.width, c.height).data; let other = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] < 240 || d[i + 1] < 240 || d[i + 2] < 240) other++;
        return other; }""")
    assert pixels > 2000
    assert messages.errors() == []
    page.close()


def _reference_visual_placements(scene: str, q: np.ndarray) -> dict[str, np.ndarray]:
    """World placements of the robot's visual geometries at q by the model file's own model, not the suite's:
    example-robot-data's full Panda (fingers at 0); the plain UR5, carried by the rail robot's base_link."""
    if scene == "panda-pose":
        full = example_robot_data.load("panda")
        data, geom_data = full.model.createData(), pin.GeometryData(full.visual_model)
        pin.updateGeometryPlacements(full.model, data, full.visual_model, geom_data, np.concatenate([q, [0.0, 0.0]]))
        return {g.name: geom_data.oMg[i].homogeneous for i, g in enumerate(full.visual_model.geometryObjects)}
    plain = example_robot_data.load("ur5")
    data, geom_data = plain.model.createData(), pin.GeometryData(plain.visual_model)
    pin.updateGeometryPlacements(plain.model, data, plain.visual_model, geom_data, q[1:])
    pin.updateFramePlacements(plain.model, data)
    rail = load_problem(scene).robot
    rail_data = rail.model.createData()
    pin.framesForwardKinematics(rail.model, rail_data, q)
    carry = rail_data.oMf[rail.model.getFrameId("base_link")] * data.oMf[plain.model.getFrameId("base_link")].inverse()
    return {g.name: (carry * geom_data.oMg[i]).homogeneous for i, g in enumerate(plain.visual_model.geometryObjects)}


@pytest.mark.parametrize("scene", ["panda-pose", "ur5-rail-window"])
def test_the_visual_meshes_are_drawn_where_the_model_files_own_model_puts_them(site, chromium, scene):
    """At three slider positions; every triangle drawn, the vertices the page decoded within 16-bit steps of coal's;
    the collision geometry hidden until ticked."""
    page, messages = _open_cell(chromium, site["index"], scene, "stepwise")
    q = site["series"][(scene, "stepwise")].q
    samples = len(q)
    worst = 0.0
    for k in (0, samples // 2, samples - 1):
        worst = max(worst, _worst(_drawn_at(page, k, "visual"), _reference_visual_placements(scene, q[k])))
    assert worst < 1e-9
    visual = visual_model(load_problem(scene).robot)
    meshes = [g.geometry for g in visual.geometry.geometryObjects]
    assert page.evaluate("window.redbenchReplay.current.visual.triangles") == sum(m.num_tris for m in meshes)
    for index in (0, len(meshes) - 1):
        vertices = np.asarray(meshes[index].vertices(), float)
        shown = np.array(page.evaluate(f"window.redbenchReplay.current.visualVertices({index})")).reshape(-1, 3)
        step = (vertices.max(axis=0) - vertices.min(axis=0)) / 65535
        assert np.all(np.abs(shown - vertices) <= step / 2 + 1e-7)  # half a step, and float32's rounding
    layers = "(w) => window.redbenchReplay.current.placements(0, w).every((d) => d.visible)"
    assert page.evaluate(layers, "visual") and not page.evaluate(layers, "collision")
    page.check("#replay-collision")
    page.uncheck("#replay-visual")
    assert page.evaluate(layers, "collision") and not page.evaluate(layers, "visual")
    assert messages.errors() == []
    page.close()


def test_a_second_cell_is_drawn_beside_the_first(site, chromium):
    page, messages = _open_cell(chromium, site["index"], "panda-pose", "stepwise", other="gpm")
    assert page.evaluate("window.redbenchReplay.current.cells") == 2
    problem = load_problem("panda-pose")
    k = 75
    page.fill("#replay-slider", str(k))
    page.dispatch_event("#replay-slider", "input")
    for cell, method in ((0, "stepwise"), (1, "gpm")):
        expected = _pinocchio_placements(problem, site["series"][("panda-pose", method)].q[k])
        for d in page.evaluate(f"window.redbenchReplay.current.placements({cell})"):
            assert np.max(np.abs(np.array(d["matrix"]).reshape(4, 4) - expected[d["name"]])) < 1e-9
    assert messages.errors() == []
    page.close()


@pytest.mark.parametrize("scene", ["panda-pose", "paper-s1"])
def test_a_cell_page_opens_on_its_replay_without_a_warning(site, chromium, scene):
    """The replay is the first thing under the cell's title, on the first screen (1400 × 1000), above its facts
    and metrics (collapsed, one click to open) and the plots; neither the page nor Vega warns (an empty cursor
    layer once gave every plot an infinite extent)."""
    page, messages = _open_cell(chromium, site["index"], scene, "stepwise")
    page.wait_for_function("() => Object.keys(window.explorer.views).length >= 6", timeout=30000)
    top = lambda selector: page.evaluate(f"document.querySelector('{selector}').getBoundingClientRect().top")  # noqa: E731
    assert top("#cell-title") < top("#cell-replay") < top("#cell-details") < top("#cell-plots")
    assert top("#replay-canvas") < 400 and not page.evaluate("document.getElementById('cell-details').open")
    assert not page.is_visible("#cell-metrics") and page.locator("#cell-metrics tbody tr").count() > 10
    page.click("#cell-details summary")
    assert page.is_visible("#cell-metrics")
    assert messages.warnings() == [] and messages.errors() == []
    page.close()


def test_without_webgl_a_message_and_the_plots_unaffected(site, chromium):
    page = chromium.new_page(viewport={"width": 1400, "height": 1000})
    errors = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.add_init_script("HTMLCanvasElement.prototype.getContext = (function (get) { return function (kind, ...a) {"
                         " return kind.startsWith('webgl') ? null : get.call(this, kind, ...a); }; })"
                         "(HTMLCanvasElement.prototype.getContext);")
    page.goto(site["index"].as_uri())
    wait_ready(page)
    first = _cell_id(page, "panda-pose", "stepwise")
    page.evaluate(f"location.hash = '#cell/{first}'")
    wait_ready(page, f"cell/{first}")
    page.wait_for_selector("#cell-replay .replay-note")
    assert "needs WebGL" in page.inner_text("#cell-replay .replay-note")
    assert page.evaluate("Object.keys(window.explorer.views).length") >= 6  # every plot drawn
    assert errors == []
    page.close()


def test_metrics_read_in_the_units_a_reader_expects_with_the_stored_value_kept(site, chromium):
    """A cell's metrics in words and mm / mrad / µs, the shown value the stored one scaled (4 digits), the exact
    stored value in title and data-value; a family or scene's error distribution on a log scale by default."""
    page, messages = _open_cell(chromium, site["index"], "panda-pose", "gpm")
    rows = page.eval_on_selector_all("#cell-metrics tbody tr", "rows => rows.map(r => [r.dataset.metric, "
                                     "...Array.from(r.children).map(c => [c.textContent, c.title, c.dataset.value])])")
    by_name = {r[0]: r[1:] for r in rows}
    for name, words, unit, scale in (("max_tracking_error_m", "max tracking error", "mm", 1e3),
                                     ("max_orientation_error_rad", "max orientation error", "mrad", 1e3),
                                     ("min_clearance_m", "min clearance", "mm", 1e3)):
        label, shown_unit, value = by_name[name][:3]
        assert label[0] == words and shown_unit[0] == unit
        stored = float(value[2])
        assert float(value[1]) == stored  # the title holds the exact stored value
        assert float(value[0]) == pytest.approx(stored * scale, rel=5e-4)
    page.evaluate("location.hash = '#groups/panda-pose'")
    wait_ready(page, "groups/panda-pose")
    assert page.is_checked("#group-log")  # max tracking error: a log scale by default
    assert page.evaluate("window.explorer.views.distribution.scale('x').type") == "log"
    assert messages.errors() == []
    page.close()
