// The redbench results explorer: a table of cells with filters and sorting, a page per cell with its
// stored series plotted (Vega-Lite), distributions per family or scene, and a comparison with a
// baseline store. Every stored string is set as text (textContent), never parsed as HTML.
"use strict";
(function () {
  const D = window.REDBENCH;
  const C = window.REDBENCH_COMPARE;
  const col = Object.fromEntries(D.columns.map((c, i) => [c, i]));
  const meta = Object.fromEntries(D.metrics.map((m) => [m.name, m]));
  const STATUSES = ["ok", "failed", "timeout", "skipped", "crashed"];
  const PAGE = 100;
  const state = {
    filters: { robot: "", group: "", method: "", params: "", status: "", text: "" },
    sort: { column: "scene", dir: 1 },
    page: 0,
    metrics: D.shown_metrics.filter((m) => D.rows.some((r) => r[col[m]] !== null)),
  };
  // what tests and users can read back: the Vega views of the open plots, the route drawn, and
  // timings: ms since the navigation started, when the first view was drawn (scripts/explore-timing)
  const explorer = (window.explorer = { views: {}, ready: false, route: null, timings: {} });

  // ---- DOM helpers: text only ----
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      if (k === "class") node.className = v;
      else if (k.startsWith("on")) node.addEventListener(k.slice(2), v);
      else node.setAttribute(k, String(v));
    }
    for (const child of children.flat()) {
      if (child === null || child === undefined) continue;
      node.append(child instanceof Node ? child : document.createTextNode(String(child)));
    }
    return node;
  }
  const $ = (id) => document.getElementById(id);
  function clear(node) {
    while (node.firstChild) node.removeChild(node.firstChild);
    return node;
  }
  function fmt(v) {
    if (v === null || v === undefined) return "–";
    if (typeof v !== "number") return String(v);
    if (Number.isInteger(v) && Math.abs(v) < 1e6) return String(v);
    return v.toPrecision(4);
  }
  // a metric as the page shows it: in the unit a reader expects (meta: label, display_unit, scale), the stored
  // value kept exact in the cell's title and data-value
  function displayed(m, v) {
    return v === null || v === undefined || typeof v !== "number" ? fmt(v) : fmt(v * meta[m].scale);
  }
  function metricTitle(m) {
    const d = meta[m];
    return d.display_unit ? `${d.label} [${d.display_unit}]` : d.label;
  }
  function cellLabel(scene, method, params, repeat) {
    return `${scene}/${method}${params === "{}" ? "" : " " + params}#${repeat}`;
  }
  function options(select, values, allLabel) {
    clear(select);
    if (allLabel !== null) select.append(el("option", { value: "" }, allLabel));
    for (const v of values) select.append(el("option", { value: v }, v));
  }
  function distinct(index, rows) {
    const seen = new Set();
    for (const r of rows) if (r[index] !== null) seen.add(String(r[index]));
    return [...seen].sort();
  }

  // ---- the cell table ----
  function matches(r) {
    const f = state.filters;
    if (f.robot && String(r[col.robot]) !== f.robot) return false;
    if (f.group && r[col.family] !== f.group) return false;
    if (f.method && r[col.method] !== f.method) return false;
    if (f.params && r[col.params] !== f.params) return false;
    if (f.status && r[col.status] !== f.status) return false;
    if (f.text) {
      const t = f.text.toLowerCase();
      if (![r[col.key], r[col.scene], r[col.message]].some((s) => String(s).toLowerCase().includes(t))) return false;
    }
    return true;
  }
  function compareValues(a, b) {
    if (a === b) return 0;
    if (a === null) return 1;
    if (b === null) return -1;
    if (typeof a === "number" && typeof b === "number") return a - b;
    return String(a).localeCompare(String(b), undefined, { numeric: true });
  }
  function sortedRows() {
    const i = col[state.sort.column];
    const rows = D.rows.filter(matches);
    rows.sort((a, b) => {
      const c = compareValues(a[i], b[i]);
      if (c !== 0) return (a[i] === null || b[i] === null) ? c : c * state.sort.dir;
      return a[col.id] - b[col.id];
    });
    return rows;
  }
  function header(column, text, title) {
    const th = el("th", { "data-column": column, title: title || null }, text);
    if (state.sort.column === column) th.classList.add(state.sort.dir > 0 ? "sorted-asc" : "sorted-desc");
    th.addEventListener("click", () => {
      state.sort = { column, dir: state.sort.column === column ? -state.sort.dir : 1 };
      renderCells();
    });
    return th;
  }
  function renderCells() {
    const rows = sortedRows();
    const pages = Math.max(1, Math.ceil(rows.length / PAGE));
    state.page = Math.min(state.page, pages - 1);
    const shown = rows.slice(state.page * PAGE, (state.page + 1) * PAGE);
    const table = $("cells-table");
    const head = clear(table.tHead);
    head.append(el("tr", null, header("scene", "scene"), header("method", "method"), header("params", "parameters"),
      header("repeat", "repeat"), header("status", "status"),
      state.metrics.map((m) => header(m, metricTitle(m), `${m}` + (meta[m].unit ? ` (stored in ${meta[m].unit})` : "")))));
    const body = clear(table.tBodies[0]);
    for (const r of shown) {
      const status = STATUSES.includes(r[col.status]) ? `status-${r[col.status]}` : null;
      body.append(el("tr", { "data-id": r[col.id], class: status, onclick: () => { location.hash = `#cell/${r[col.id]}`; } },
        el("td", null, r[col.scene]), el("td", null, r[col.method]), el("td", null, r[col.params]),
        el("td", { class: "num" }, r[col.repeat]), el("td", null, r[col.status]),
        state.metrics.map((m) => el("td", { class: "num", "data-value": r[col[m]],
          title: r[col[m]] === null ? null : `${r[col[m]]} ${meta[m].unit}`.trim() }, displayed(m, r[col[m]])))));
    }
    $("cells-count").textContent = `${rows.length} of ${D.rows.length} cells match` +
      (rows.length > PAGE ? `; ${PAGE} a page` : "");
    $("page-label").textContent = `page ${state.page + 1} of ${pages}`;
    $("page-prev").disabled = state.page === 0;
    $("page-next").disabled = state.page >= pages - 1;
  }
  function setUpCells() {
    const robots = distinct(col.robot, D.rows);
    options($("filter-robot"), robots, "all");
    options($("filter-group"), distinct(col.family, D.rows), "all");
    options($("filter-method"), distinct(col.method, D.rows), "all");
    options($("filter-params"), distinct(col.params, D.rows), "all");
    options($("filter-status"), distinct(col.status, D.rows), "all");
    for (const [name, id] of [["robot", "filter-robot"], ["group", "filter-group"], ["method", "filter-method"],
      ["params", "filter-params"], ["status", "filter-status"], ["text", "filter-text"]]) {
      $(id).addEventListener("input", (e) => {
        state.filters[name] = e.target.value;
        state.page = 0;
        renderCells();
      });
    }
    const choices = $("column-choices");
    for (const m of D.metrics) {
      const box = el("input", { type: "checkbox", value: m.name, checked: state.metrics.includes(m.name) });
      box.addEventListener("change", () => {
        state.metrics = D.metrics.map((x) => x.name).filter((n) =>
          choices.querySelector(`input[value="${n}"]`).checked);
        renderCells();
      });
      choices.append(el("label", null, box, " " + m.name));
    }
    $("page-prev").addEventListener("click", () => { state.page -= 1; renderCells(); });
    $("page-next").addEventListener("click", () => { state.page += 1; renderCells(); });
  }

  // ---- one cell: facts, metrics, series plots ----
  // series files: data/series/ID.js (this store: {series}) and data/baseline/ID.js (the baseline
  // store's cell matched to cell ID: {cell, series}), each calling REDBENCH_SERIES(name, data) when loaded
  const pending = {};
  const seriesCache = {};
  window.REDBENCH_SERIES = function (name, data) {
    seriesCache[name] = data;
    if (pending[name]) pending[name].resolve(data);
  };
  function loadSeries(name) {
    if (seriesCache[name]) return Promise.resolve(seriesCache[name]);
    if (pending[name]) return pending[name].promise;
    let resolve, reject;
    const promise = new Promise((a, b) => { resolve = a; reject = b; });
    pending[name] = { promise, resolve };
    const script = el("script", { src: `data/${name}.js` });
    script.addEventListener("error", () => { delete pending[name]; reject(new Error(`data/${name}.js is missing`)); });
    document.head.append(script);
    return promise;
  }
  const baselineIds = new Set(D.baseline || []);
  // the baseline store's cell matched to row ``row``: the row with A's own key, status, message,
  // provenance and metrics (scene, method, parameters and repeat are the match)
  async function baselineRow(row) {
    const data = await loadSeries(`baseline/${row[col.id]}`);
    const out = row.slice();
    for (const c of ["key", "status", "message", "resolved_params", "method_origin"]) out[col[c]] = data.cell[c];
    for (const m of D.metrics) out[col[m.name]] = data.cell.metrics[m.name] ?? null;
    out.seriesFile = data.series ? `baseline/${row[col.id]}` : null;
    return out;
  }
  // the series file of a row: the baseline's (set by baselineRow), its own, or null (none stored)
  const seriesFile = (r) => ("seriesFile" in r ? r.seriesFile : r[col.series] ? `series/${r[col.id]}` : null);
  function f64(b64) {
    if (b64 === null || b64 === undefined) return null;
    const bin = atob(b64);
    const view = new DataView(new ArrayBuffer(bin.length));
    for (let i = 0; i < bin.length; i++) view.setUint8(i, bin.charCodeAt(i));
    const out = new Float64Array(bin.length / 8);
    for (let i = 0; i < out.length; i++) out[i] = view.getFloat64(8 * i, true);
    return out;
  }
  function decode(s) {
    const cols = {};
    for (const c of ["t", "q", "target", "end_point", "d_min", "clearance", "h", "step_s", "orientation_error"]) {
      cols[c] = f64(s[c]);
    }
    cols.contacts = s.contacts;
    cols.samples = s.samples;
    cols.joints = s.joints;
    return cols;
  }
  function lineSpec(title, records, yTitle, options) {
    const o = options || {};
    const layers = [{
      // on a log scale an exact 0 has no place: left out of the drawing (the data keeps it)
      ...(o.scale && o.scale.type === "log" ? { transform: [{ filter: "datum.value > 0" }] } : {}),
      mark: { type: "line", point: records.length <= 200, interpolate: o.interpolate || "linear" },
      encoding: {
        x: { field: o.x || "t", type: "quantitative", title: o.xTitle || "t [s]" },
        y: { field: "value", type: "quantitative", title: yTitle,
          axis: o.format || o.scale ? { format: o.format || "~g" } : {}, ...(o.scale ? { scale: o.scale } : {}) },
        color: o.color ? { field: o.color, type: "nominal", title: null } : { value: "#1f77b4" },
        strokeDash: o.dash ? { field: o.dash, type: "nominal", title: null } : { value: [1, 0] },
        tooltip: [{ field: o.x || "t", type: "quantitative" }, { field: "value", type: "quantitative", format: ".6~g" },
          { field: "stored", type: "quantitative", title: "stored (SI)", format: ".17~g" }],
      },
    }];
    // the replay's cursor: a vertical rule at the shown sample (data "cursor", set by moveCursors); at the first
    // sample until the replay moves it (an empty data set would give the x scale an infinite extent)
    const xField = o.x || "t";
    const first = records.reduce((m, r) => (Number.isFinite(r[xField]) && r[xField] < m ? r[xField] : m), Infinity);
    layers.push({ data: { name: "cursor", values: Number.isFinite(first) ? [{ [xField]: first }] : [] },
      mark: { type: "rule", color: "#444", strokeWidth: 1 },
      encoding: { x: { field: o.x || "t", type: "quantitative" } } });
    if (o.rules && o.rules.length) {
      layers.push({
        data: { name: "rules", values: o.rules },
        layer: [
          { mark: { type: "rule", strokeDash: [4, 3] },
            encoding: { y: { field: "value", type: "quantitative" }, color: { value: "#c00000" } } },
          { mark: { type: "text", align: "left", dx: 3, dy: -5, color: "#c00000" },
            encoding: { y: { field: "value", type: "quantitative" }, x: { value: 0 }, text: { field: "label" } } },
        ],
      });
    }
    return {
      $schema: "https://vega.github.io/schema/vega-lite/v6.json",
      title, width: 480, height: 200,
      data: { name: "values", values: records },
      layer: layers,
    };
  }
  async function plot(container, name, spec) {
    const div = el("div", { class: "plot", id: `plot-${name}` });
    container.append(div);
    const result = await vegaEmbed(div, spec, { actions: false, renderer: "canvas" });
    explorer.views[name] = result.view;
  }
  // one cell's series as plot records, each tagged with the cell ("A" or "B" when two are shown)
  // a length (m) or angle (rad) as plotted, in mm or mrad, with the stored SI value beside it
  const milli = (v) => ({ value: v * 1e3, stored: v });
  function seriesRecords(tag, row, s) {
    const n = s.samples, J = s.joints, t = s.t;
    const out = { error: [], orientation: [], distance: [], criterion: [], joints: [], velocities: [], steps: [] };
    for (let k = 0; k < n; k++) {
      let sum = 0;
      for (let i = 0; i < 3; i++) {
        const d = s.end_point[3 * k + i] - s.target[3 * k + i];
        sum += d * d;
      }
      out.error.push({ cell: tag, t: t[k], ...milli(Math.sqrt(sum)) });
      if (s.orientation_error) out.orientation.push({ cell: tag, t: t[k], ...milli(s.orientation_error[k]) });
      out.distance.push({ cell: tag, t: t[k], quantity: "d_min", ...milli(s.d_min[k]) });
      out.distance.push({ cell: tag, t: t[k], quantity: "clearance", ...milli(s.clearance[k]) });
      out.criterion.push({ cell: tag, t: t[k], quantity: "H_v", value: s.h[k], stored: s.h[k] });
      for (let j = 0; j < J; j++) out.joints.push({ cell: tag, t: t[k], joint: `q${j + 1}`, value: s.q[J * k + j] });
      if (k + 1 < n) {
        for (let j = 0; j < J; j++) {
          out.velocities.push({ cell: tag, t: t[k], joint: `q${j + 1}`,
            value: (s.q[J * (k + 1) + j] - s.q[J * k + j]) / (t[k + 1] - t[k]) });
        }
      }
      if (k >= 1) out.steps.push({ cell: tag, step: k, value: s.step_s[k] * 1e6, stored: s.step_s[k] });
    }
    return out;
  }
  // max over joints of |q̇|, |q̈|, |q⃛| over its limit at every sample, with the harness's differencing
  // (executability.py): the ratios the "executable as timed" verdict is made of
  function limitRecords(tag, s, limits) {
    const out = [];
    if (!limits) return out;
    const n = s.samples, J = s.joints, t = s.t;
    let d = [];
    for (let k = 0; k + 1 < n; k++) {
      const row = [];
      for (let j = 0; j < J; j++) row.push((s.q[J * (k + 1) + j] - s.q[J * k + j]) / (t[k + 1] - t[k]));
      d.push(row);
    }
    const names = [["velocity", "speed / limit"], ["acceleration", "acceleration / limit"], ["jerk", "jerk / limit"]];
    for (let order = 0; order < 3; order++) {
      const [kind, label] = names[order];
      if (order > 0) {
        const next = [];
        for (let k = 0; k + 1 < d.length; k++) {
          const dt = t[k + order + 1] - t[k + order];
          next.push(d[k].map((v, j) => (d[k + 1][j] - v) / dt));
        }
        d = next;
      }
      const lim = limits[kind];
      if (!lim) continue;
      for (let k = 0; k < d.length; k++) {
        let worst = 0;
        for (let j = 0; j < J; j++) worst = Math.max(worst, Math.abs(d[k][j]) / lim[j]);
        out.push({ cell: tag, t: t[k], quantity: label, value: worst });
      }
    }
    return out;
  }
  async function renderSeries(entries) {
    const box = clear($("cell-plots"));
    const two = entries.length > 1;
    const records = entries.map(({ tag, row, s }) => seriesRecords(tag, row, s));
    const all = (name) => records.flatMap((r) => r[name]);
    // one quantity: colour by cell when two are shown; several: colour by quantity, dashes by cell
    const single = two ? { color: "cell" } : {};
    const several = (field) => (two ? { color: field, dash: "cell" } : { color: field });
    const marks = D.scenes[entries[0].row[col.scene]] || {};
    const rules = [];
    if (typeof marks.lambda_m === "number") {
      rules.push({ ...milli(marks.lambda_m), label: `λ = ${fmt(marks.lambda_m * 1e3)} mm` });
    }
    if (typeof marks.r_m === "number") {
      rules.push({ ...milli(marks.r_m),
        label: marks.dmin === "centre" ? `r = ${fmt(marks.r_m * 1e3)} mm` : "r = 0 (surface d_min)" });
    }
    // errors span decades (1e-13 to 1 mm): a log scale (an exact 0, as at q0, has no place on it and is not drawn)
    const decades = { type: "log" };
    const plots = [["error", lineSpec("task error ‖p − x‖ (harness FK to the path; log scale, exact zeros not drawn)",
      all("error"), "error [mm]", { ...single, scale: decades })]];
    if (all("orientation").length) {
      plots.push(["orientation", lineSpec("orientation error ‖log3(R_dᵀR)‖ (log scale, exact zeros not drawn)", all("orientation"),
        "error [mrad]", { ...single, scale: decades })]);
    }
    // the best achievable (redbench best) at the scene's own samples, beside the first cell's series
    const best = marks.best;
    const first = entries[0].s;
    const bestShown = best && best.clearance.length === first.samples;
    const distance = all("distance"), criterion = all("criterion");
    if (bestShown) {
      for (let k = 0; k < first.samples; k++) {
        distance.push({ cell: "best", t: first.t[k], quantity: "best achievable clearance", ...milli(best.clearance[k]) });
        criterion.push({ cell: "best", t: first.t[k], quantity: "least-criterion optimum H_v", value: best.h[k],
          stored: best.h[k] });
      }
    }
    plots.push(["distance", lineSpec("d_min (criterion) and clearance (coal), λ and r marked" +
      (bestShown ? "; the best achievable clearance (dynamic programming, knows the whole path)" : ""), distance,
      "distance [mm]", { ...several("quantity"), rules })]);
    plots.push(["criterion", lineSpec("H_v (Eq. 5)" + (bestShown ? "; the least-criterion optimum's" : ""), criterion,
      "H_v", bestShown ? several("quantity") : single)]);
    plots.push(["joints", lineSpec("joint positions", all("joints"), "q [rad or m]", several("joint"))]);
    plots.push(["velocities", lineSpec("joint velocities (q_{k+1} − q_k)/(t_{k+1} − t_k)", all("velocities"),
      "q̇ [rad/s or m/s]", { ...several("joint"), interpolate: "step-after" })]);
    const limitRows = entries.flatMap(({ tag, s }) => limitRecords(tag, s, marks.limits));
    if (limitRows.length) {
      plots.push(["limits", lineSpec("joint speed, acceleration and jerk over the robot's published limits (max over " +
        "joints; above 1: not executable as timed)", limitRows, "ratio to the limit",
        { ...several("quantity"), rules: [{ value: 1, label: "limit" }], interpolate: "step-after" })]);
    }
    plots.push(["steps", lineSpec("time per step (the method's own step, stored)", all("steps"), "step time [µs]",
      { ...single, x: "step", xTitle: "step", format: "~s" })]);
    // the replay opens the page (above the facts, collapsed, and the plots)
    const replayBox = el("div", { id: "cell-replay" });
    clear($("cell-replay-slot")).append(replayBox);
    for (const [name, spec] of plots) await plot(box, name, spec);
    if (window.redbenchReplay) {
      // the robot's visual meshes (data/visual/ID.js), where its model file has them; without the file, the
      // replay draws the collision geometry alone
      const visualId = marks.replay && marks.replay.visual;
      const visual = visualId ? await loadSeries(`visual/${visualId}`).catch(() => null) : null;
      window.redbenchReplay.show(replayBox, marks.replay, entries, moveCursors, visual);
    } else {
      replayBox.append(el("p", { class: "replay-note" }, "The 3-D replay's script did not load; the plots are unaffected."));
    }
  }
  // every open plot's cursor to sample k at time t (s)
  function moveCursors(k, t) {
    explorer.cursor = { k, t };
    for (const view of Object.values(explorer.views)) {
      view.data("cursor", [{ t, step: k }]);
      view.runAsync().catch((e) => console.error(e));
    }
  }
  // a cell's page; with ``otherId``, a second cell of the same scene beside it (columns A and B, both
  // series in the same plots)
  async function renderCell(id, otherId) {
    explorer.views = {};
    if (window.redbenchReplay) window.redbenchReplay.stop();
    clear($("cell-plots"));
    clear($("cell-replay-slot"));
    const row = D.rows[id];
    const withBaseline = otherId === "baseline";
    const missingOther = withBaseline ? !baselineIds.has(id) : otherId !== undefined && !D.rows[otherId];
    if (!row || missingOther) {
      $("cell-title").textContent = `no cell ${row ? otherId : id}`;
      return;
    }
    const label = (r) => cellLabel(r[col.scene], r[col.method], r[col.params], r[col.repeat]);
    // columns A and B: another cell of this store beside this one, or the baseline run's A beside this B
    const other = withBaseline ? await baselineRow(row) : D.rows[otherId];
    let rows, names;
    if (withBaseline) {
      rows = [other, row];
      names = ["A (baseline)", "B (this store)"];
      $("cell-title").textContent = `${label(row)}: the baseline run (A) and this store (B)`;
    } else {
      rows = other ? [row, other] : [row];
      names = ["A", "B"];
      $("cell-title").textContent = other ? `A: ${label(row)}  B: ${label(other)}` : label(row);
    }
    const beside = $("cell-other");
    options(beside, [], "none");
    if (baselineIds.has(row[col.id])) beside.append(el("option", { value: "baseline" }, "this cell in the baseline run (A)"));
    for (const r of D.rows) {
      if (r[col.scene] === row[col.scene] && r[col.id] !== row[col.id]) {
        beside.append(el("option", { value: r[col.id] }, `${r[col.method]} ${r[col.params]} #${r[col.repeat]}`));
      }
    }
    beside.value = withBaseline ? "baseline" : other ? String(other[col.id]) : "";
    const facts = $("cell-facts");
    clear(facts.tHead).append(el("tr", null, el("th", null, "fact"), rows.map((r, i) => el("th", null, other ? names[i] : "value"))));
    const factRows = clear(facts.tBodies[0]);
    for (const c of ["scene", "family", "robot", "method", "params", "repeat", "status", "message", "resolved_params",
      "method_origin", "diagnostics", "timed_on", "key"]) {
      factRows.append(el("tr", null, el("th", null, c), rows.map((r, i) =>
        el("td", { "data-fact": c, "data-cell": "AB"[i] }, r[col[c]] === null ? "–" : r[col[c]]))));
    }
    const table = $("cell-metrics");
    clear(table.tHead).append(el("tr", null, el("th", null, "metric"), el("th", null, "unit"),
      rows.map((r, i) => el("th", null, other ? `value (${names[i]})` : "value")), el("th", null, "stored as")));
    const body = clear(table.tBodies[0]);
    for (const m of D.metrics) {
      const values = rows.map((r) => r[col[m.name]]);
      if (values.every((v) => v === null)) continue;
      body.append(el("tr", { "data-metric": m.name }, el("td", { title: m.name }, m.label), el("td", null, m.display_unit),
        values.map((v, i) => el("td", { class: "num", "data-value": v, "data-cell": "AB"[i], title: v === null ? null : String(v) },
          displayed(m.name, v))), el("td", { class: "stored-as" }, `${m.name} [${m.unit || "1"}]`)));
    }
    $("cell-details-summary").textContent = `the cell's facts and its ${body.children.length} stored metrics ` +
      `(status ${rows.map((r) => r[col.status]).join(" / ")}): click to ${$("cell-details").open ? "close" : "open"}`;
    const note = $("cell-series-note");
    const missing = rows.filter((r) => seriesFile(r) === null);
    if (missing.length) {
      note.textContent = missing.map((r) => `${label(r)}: ` + (r[col.status] === "ok"
        ? "no series stored (the matrix keeps series for some cells of a family only)."
        : "no series, the cell did not finish ok.")).join(" ");
      if (missing.length === rows.length) return;
    } else {
      note.textContent = "Series as stored by the harness (SI units).";
    }
    try {
      const entries = [];
      for (const [i, r] of rows.entries()) {
        const name = seriesFile(r);
        if (name === null) continue;
        const tag = !other ? "" : withBaseline ? names[i] : `${names[i]}: ${r[col.method]} ${r[col.params]}`;
        entries.push({ tag, row: r, s: decode((await loadSeries(name)).series) });
      }
      await renderSeries(entries);
    } catch (err) {
      note.textContent = `The series could not be shown: ${err.message}`;
    }
  }

  // ---- families and scenes: distributions and summaries ----
  function setUpGroups() {
    const groups = [...new Set(D.groups.map((g) => g.group))].sort();
    options($("group-choice"), groups, null);
    options($("group-metric"), D.metrics.filter((m) => D.rows.some((r) => r[col[m.name]] !== null)).map((m) => m.name), null);
    $("group-metric").value = "max_tracking_error_m";
    // errors that span decades start on a log scale (the metric's default; the box stays the reader's to change)
    $("group-log").checked = !!meta["max_tracking_error_m"].log;
    $("group-metric").addEventListener("input", () => { $("group-log").checked = !!meta[$("group-metric").value].log; });
    for (const id of ["group-choice", "group-metric", "group-log"]) {
      $(id).addEventListener("input", () => {
        const hash = `#groups/${encodeURIComponent($("group-choice").value)}`;
        if (location.hash !== hash) location.hash = hash; // the route draws it
        else renderGroup($("group-choice").value);
      });
    }
  }
  function rate(r) {
    if (!r[1]) return "–";
    return `${(100 * r[0] / r[1]).toFixed(1)} % [${(100 * r[2]).toFixed(1)}, ${(100 * r[3]).toFixed(1)}] (${r[0]}/${r[1]})`;
  }
  async function renderGroup(name) {
    explorer.views = {};
    if (name && $("group-choice").value !== name) $("group-choice").value = name;
    const group = $("group-choice").value;
    const metric = $("group-metric").value;
    const log = $("group-log").checked;
    const summaries = D.groups.filter((g) => g.group === group);
    const table = $("group-table");
    const head = clear(table.tHead);
    head.append(el("tr", null, el("th", null, "method"), el("th", null, "cells"), el("th", null, "instances"),
      el("th", null, "success (95 % Wilson)"), el("th", null, "collision free (95 % Wilson)"),
      D.shown_metrics.map((m) => el("th", { title: m }, `median ${metricTitle(m)}`))));
    const body = clear(table.tBodies[0]);
    for (const g of summaries) {
      body.append(el("tr", { "data-label": g.label }, el("td", null, g.label), el("td", { class: "num" }, g.cells),
        el("td", { class: "num" }, g.instances), el("td", null, rate(g.success)), el("td", null, rate(g.collision_free)),
        D.shown_metrics.map((m) => el("td", { class: "num", "data-value": g.medians[m],
          title: g.medians[m] === null ? null : String(g.medians[m]) }, displayed(m, g.medians[m])))));
    }
    pairedTables(clear($("group-paired")), group);
    const values = D.rows.filter((r) => r[col.family] === group && r[col.status] === "ok" && r[col[metric]] !== null &&
      (!log || r[col[metric]] > 0)).map((r) => ({ method: r[col.label], value: r[col[metric]] * meta[metric].scale,
      stored: r[col[metric]] }));
    $("group-note").textContent = `${values.length} ok cells of ${group} with a value of ${metric}` +
      (summaries.length && summaries[0].kind === "family" ? " (one per instance and method)" : "");
    const box = clear($("group-plot"));
    if (!values.length) return;
    const spec = {
      $schema: "https://vega.github.io/schema/vega-lite/v6.json",
      title: `${meta[metric].label} over the ok cells of ${group}` + (log ? " (log scale)" : ""),
      width: 640,
      data: { name: "values", values },
      mark: { type: "boxplot", extent: "min-max" },
      encoding: {
        y: { field: "method", type: "nominal", title: null },
        x: { field: "value", type: "quantitative", title: metricTitle(metric),
          scale: log ? { type: "log" } : { type: "linear", zero: false } },
      },
    };
    await plot(box, "distribution", spec);
    if (summaries.length && summaries[0].kind === "family") await pairedPlot(box, group, metric);
  }
  // a family's paired tests, as the report prints them (paired_payload.py): collision free by McNemar, min
  // clearance as wins / ties / losses at the practical margin; a failed run is not clear and ranks below every
  // clearance; each p raw and Holm-adjusted over every test of the store's families. Non-finite values arrive
  // as "inf", "-inf", "nan".
  const finite = (v) => typeof v === "number";
  const pValue = (v) => (finite(v) ? v.toPrecision(2) : "–");
  const points = (v) => (finite(v) ? `${v >= 0 ? "+" : "−"}${Math.abs(100 * v).toFixed(1)}` : "–");
  function numberCell(text, stored) {
    return el("td", { class: "num", "data-value": String(stored), title: String(stored) }, text);
  }
  function pairedTables(box, group) {
    const P = D.paired && D.paired.families[group];
    explorer.pairedTests = P || null;
    if (!P) return;
    const alpha = 0.05, ref = P.reference;
    box.append(el("h3", null, `Paired tests on ${group}'s ${P.instances} instances: ${ref} against each method`),
      el("p", { class: "paired-note" }, `As the report prints them. A failed run is counted once: not completed and ` +
        `collision free in the primary outcome, and left out of the clearance comparison (compared where both ` +
        `finished). Each p is shown raw and Holm-adjusted over all ${D.paired.tests} ` +
        `tests of this store's families; a verdict needs Holm p < ${alpha}. A clearance difference under the practical ` +
        `margin of ${fmt(D.paired.margin_m * 1e3)} mm is a tie.`));
    const binary = el("table", { id: "paired-collision-free" });
    binary.append(el("caption", null, "Completed and collision free (primary outcome): instances clear for both, one " +
      "or neither; each method's failed / collided instances; the difference of the two rates with the exact " +
      "conditional interval McNemar's test inverts, simultaneous over the store's tests (level 1 − 0.05/m); " +
      "McNemar's exact test on the discordant instances; the " +
      "difference detected with 80 % power at Holm's first-step level"));
    binary.append(el("thead", null, el("tr", null, ["pair", "instances", "both", `only ${ref}`, "only the other",
      "neither", `${ref} failed / collided`, "other failed / collided", "difference [pp]", "McNemar p", "Holm p",
      "detectable at 80 % power [pp]", "verdict"].map((h) => el("th", null, h)))));
    const bBody = el("tbody");
    for (const t of P.collision_free) {
      const verdict = finite(t.holm) && t.holm < alpha ? `${t.a_only > t.b_only ? t.a : t.b} clear more often`
        : "no difference shown";
      bBody.append(el("tr", { "data-pair": `${t.a} vs ${t.b}` }, el("td", null, `${t.a} vs ${t.b}`),
        numberCell(t.n, t.n), numberCell(t.both, t.both), numberCell(t.a_only, t.a_only), numberCell(t.b_only, t.b_only),
        numberCell(t.neither, t.neither),
        el("td", { class: "num" }, `${t.a_failed} / ${t.a_collided}`),
        el("td", { class: "num" }, `${t.b_failed} / ${t.b_collided}`),
        numberCell(`${points(t.difference)} [${points(t.low)}, ${points(t.high)}]`, t.difference),
        numberCell(pValue(t.p), t.p), numberCell(pValue(t.holm), t.holm),
        numberCell(finite(t.detectable) ? (100 * t.detectable).toFixed(1) : "none at this discordance", t.detectable),
        el("td", null, verdict)));
    }
    binary.append(bBody);
    const metric = el("table", { id: "paired-clearance" });
    metric.append(el("caption", null, `Min clearance (secondary outcome), ${ref} − the other, where both finished: ` +
      `wins / ties / losses of ${ref} at the ${fmt(D.paired.margin_m * 1e3)} mm margin, the sign test on wins ` +
      "against losses, the effect (wins − losses) / n with the exact conditional interval the sign test inverts, " +
      "simultaneous over the store's tests"));
    metric.append(el("thead", null, el("tr", null, ["pair", "both finished", "left out (a failed run)",
      "wins / ties / losses", "sign test p", "Holm p", "(wins − losses) / n [pp]", "verdict"].map((h) => el("th", null, h)))));
    const mBody = el("tbody");
    for (const t of P.clearance) {
      const verdict = finite(t.holm) && t.holm < alpha ? `${t.wins > t.losses ? t.a : t.b} keeps more clearance`
        : t.wins + t.losses === 0 ? "tie (every difference under the margin)" : "no difference shown";
      mBody.append(el("tr", { "data-pair": `${t.a} vs ${t.b}` }, el("td", null, `${t.a} vs ${t.b}`),
        numberCell(t.pairs, t.pairs), numberCell(t.left_out, t.left_out),
        el("td", { class: "num", "data-wins": t.wins, "data-ties": t.ties, "data-losses": t.losses },
          `${t.wins} / ${t.ties} / ${t.losses}`),
        numberCell(pValue(t.p), t.p), numberCell(pValue(t.holm), t.holm),
        numberCell(`${points(t.effect)} [${points(t.low)}, ${points(t.high)}]`, t.effect),
        el("td", null, verdict)));
    }
    metric.append(mBody);
    box.append(binary, metric);
  }
  // a family's paired view: per instance, the reference method's value minus each other method's (both ok; the
  // median over repeats), as the report's paired tables pair them; the reference is stepwise where it ran
  function pairedDifferences(group, metric) {
    const byInstance = {};
    for (const r of D.rows) {
      if (r[col.family] !== group || r[col.status] !== "ok" || r[col[metric]] === null) continue;
      const cells = (byInstance[r[col.scene]] = byInstance[r[col.scene]] || {});
      (cells[r[col.label]] = cells[r[col.label]] || []).push(r[col[metric]]);
    }
    const median = (v) => {
      const s = v.slice().sort((a, b) => a - b), m = s.length >> 1;
      return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
    };
    const labels = new Set(Object.values(byInstance).flatMap((c) => Object.keys(c)));
    const reference = labels.has("stepwise") ? "stepwise" : [...labels].sort()[0];
    const out = [];
    for (const [scene, cells] of Object.entries(byInstance)) {
      if (!cells[reference]) continue;
      for (const [label, values] of Object.entries(cells)) {
        if (label === reference) continue;
        const stored = median(cells[reference]) - median(values);
        out.push({ method: `${reference} − ${label}`, scene, stored, value: stored * meta[metric].scale });
      }
    }
    return { reference, pairs: out };
  }
  async function pairedPlot(box, group, metric) {
    const { reference, pairs } = pairedDifferences(group, metric);
    explorer.paired = { reference, pairs };
    if (!pairs.length) return;
    box.append(el("p", { class: "paired-note" }, `Paired on the same instances: ${reference} minus each method ` +
      `(${pairs.length} pairs where both ran ok; the paired tests under the table count the failed runs and test the differences).`));
    await plot(box, "paired", {
      $schema: "https://vega.github.io/schema/vega-lite/v6.json",
      title: `paired differences of ${meta[metric].label}, ${reference} − each method, per instance`,
      width: 640,
      data: { name: "values", values: pairs },
      layer: [
        { mark: { type: "boxplot", extent: "min-max" },
          encoding: { y: { field: "method", type: "nominal", title: null },
            x: { field: "value", type: "quantitative", title: `difference [${meta[metric].display_unit || "1"}]` } } },
        { data: { values: [{ zero: 0 }] }, mark: { type: "rule", color: "#c00000", strokeDash: [4, 3] },
          encoding: { x: { field: "zero", type: "quantitative" } } },
      ],
    });
  }

  // ---- comparison with a baseline store ----
  function renderCompare() {
    if (!C) {
      $("compare-summary").textContent = "No comparison: build the site with --baseline A to compare a store A with this one.";
      return;
    }
    $("compare-summary").textContent = `${C.summary} (A: ${C.a}, B: ${C.b}; threshold ${C.threshold})`;
    const columns = ["cell", "metric", "A", "B", "change", ""];
    // B is this site's store: a compared cell opens its page here
    const idOf = new Map(D.rows.map((r) => [JSON.stringify([r[col.scene], r[col.method], r[col.params], r[col.repeat]]), r[col.id]]));
    const fill = (table, rows) => {
      clear(table.tHead).append(el("tr", null, columns.map((c) => el("th", null, c))));
      const body = clear(table.tBodies[0]);
      for (const [scene, method, params, repeat, metric, a, b, change, regression] of rows) {
        const id = idOf.get(JSON.stringify([scene, method, params, repeat]));
        body.append(el("tr", { class: regression ? "regression" : null, "data-metric": metric, "data-id": id,
          title: id === undefined ? null : "open this cell (B)", onclick: id === undefined ? null : () => { location.hash = `#cell/${id}`; } },
          el("td", null, cellLabel(scene, method, params, repeat)), el("td", null, metric),
          el("td", { class: "num", "data-value": a }, fmt(a)), el("td", { class: "num", "data-value": b }, fmt(b)),
          el("td", { class: "num" }, change === null ? "–" : `${(100 * change).toFixed(1)} %`),
          el("td", { class: "flag" }, regression ? "REGRESSION" : "")));
      }
    };
    fill($("compare-regressions"), C.regressions);
    fill($("compare-changes"), C.changes);
    $("compare-changes-note").textContent = C.changes_total > C.changes.length
      ? `${C.changes.length} of ${C.changes_total} changes shown` : `${C.changes_total} changes`;
    const only = clear($("compare-only"));
    for (const [which, rows] of [["only in A", C.only_a], ["only in B", C.only_b]]) {
      for (const [scene, method, params, repeat] of rows) only.append(el("li", null, `${which}: ${cellLabel(scene, method, params, repeat)}`));
    }
    if (!only.firstChild) only.append(el("li", null, "none"));
  }

  // ---- routing ----
  function show(view) {
    for (const v of ["cells", "cell", "groups", "compare"]) $(`view-${v}`).hidden = v !== view;
    for (const a of document.querySelectorAll("nav a[data-view]")) {
      a.classList.toggle("current", a.dataset.view === view || (view === "cell" && a.dataset.view === "cells"));
    }
  }
  async function route() {
    explorer.ready = false;
    const hash = decodeURIComponent(location.hash.slice(1));
    explorer.route = null;
    if (hash.startsWith("cell/")) {
      show("cell");
      const [id, other] = hash.slice(5).split("/vs/");
      const against = other === undefined ? undefined : other === "baseline" ? "baseline" : Number(other);
      await renderCell(Number(id), against);
    } else if (hash.startsWith("groups")) {
      show("groups");
      await renderGroup(hash.slice(7));
    } else if (hash === "compare") {
      show("compare");
      renderCompare();
    } else {
      show("cells");
      renderCells();
    }
    explorer.route = hash;
    if (explorer.timings.firstView === undefined) explorer.timings.firstView = performance.now();
    explorer.ready = true;
  }

  const run = D.run;
  $("title").textContent = `redbench explorer: ${run.matrix}`;
  document.title = `redbench explorer: ${run.matrix}`;
  $("run-facts").textContent = `${run.cells} cells of the latest run of matrix ${run.matrix}, started ${run.started}, ` +
    `code ${run.code_version}; store ${run.store}; site built ${run.generated}`;
  if (D.links.report) {
    const link = $("report-link");
    link.href = D.links.report;
    link.hidden = false;
  }
  setUpCells();
  setUpGroups();
  $("cell-other").addEventListener("input", (e) => {
    const id = decodeURIComponent(location.hash.slice(1)).slice(5).split("/vs/")[0];
    location.hash = e.target.value === "" ? `#cell/${id}` : `#cell/${id}/vs/${e.target.value}`;
  });
  // a view that cannot be drawn is a console error (the browser tests fail on any)
  window.addEventListener("hashchange", () => { route().catch((e) => console.error(e)); });
  route().catch((e) => console.error(e));
})();
