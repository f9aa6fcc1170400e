"""``redbench report DIR``: ``DIR/report.md`` and a standalone ``DIR/report.html`` from the
store alone (figures in ``DIR/figures/``, embedded in the HTML)."""

from __future__ import annotations

import datetime as dt
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from redbench.errors import RedbenchError
from redbench.outputs import write_atomically
from redbench.problem.instance_names import family_of
from redbench.reporting import figures
from redbench.reporting.answers import answers_table
from redbench.reporting.best_gaps import best_achievable_blocks
from redbench.reporting.certified_gaps import certified_blocks
from redbench.reporting.claims import MISSING, evaluate_claims
from redbench.reporting.comparable import TIE_MARGINS, marks, rankable, tied_best
from redbench.reporting.document import Document, Figure, Heading, Link, Paragraph, Table
from redbench.reporting.family_report import family_cells, family_section
from redbench.reporting.formatting import fmt
from redbench.reporting.machines import timing_machines
from redbench.reporting.pooled import summary_table
from redbench.reporting.results_view import ResultsView
from redbench.reporting.spatial_checks import spatial_checks
from redbench.running.robustness import DIVERGED_DQ, probe_flags

# (column, header, scale to the shown unit, lower is better)
SCENE_COLUMNS = (
    ("max_tracking_error_m", "max error [mm]", 1e3, True),
    ("rms_tracking_error_m", "RMS error [mm]", 1e3, True),
    ("max_orientation_error_rad", "max orientation error [mrad]", 1e3, True),
    ("min_clearance_m", "min clearance [mm]", 1e3, False),
    ("collisions", "collisions [samples]", 1, True),
    ("velocity_fluctuation", "velocity fluctuation* [rad/s]", 1, True),
    ("rms_joint_acceleration", "RMS joint acc.* [rad/s²]", 1, True),
    ("velocity_variation", "velocity variation [rad/s]", 1, True),
    ("joint_travel_per_m", "joint travel [rad/m]", 1, True),
    ("velocity_fluctuation_prismatic", "prismatic velocity fluctuation* [m/s]", 1, True),
    ("velocity_variation_prismatic", "prismatic velocity variation [m/s]", 1, True),
    ("speed_limit_ratio", "speed / limit*", 1, True),
    ("acceleration_limit_ratio", "acceleration / limit*, rest to rest", 1, True),
    ("acceleration_limit_ratio_in_motion", "acceleration / limit*, between samples", 1, True),
    ("jerk_limit_ratio", "jerk / limit*, rest to rest", 1, True),
    ("executable_as_timed", "executable as timed, rest to rest (1 yes, 0 no)", 1, False),
    ("executable_in_motion", "executable between samples (1 yes, 0 no)", 1, False),
    ("duration_ratio", "time-optimal / scene duration", 1, True),
    ("median_step_s", "median step [µs]", 1e6, True),
)
EXPLORER = "explore/index.html"  # where redbench explore DIR writes its site
MAX_FAILURES_SHOWN = 50


def family_summaries(cells: pd.DataFrame) -> dict:
    """Per family in the run, its draw summary (instances, rejections) over the run's range of instances,
    recomputed from the family file."""
    from redbench.errors import RedbenchError
    from redbench.problem.families import resolve_family_path, summarise
    from redbench.problem.instance_names import split_instance_name

    out = {}
    for family, group in family_cells(cells).groupby("family"):
        try:
            indices = [split_instance_name(scene)[1] for scene in group.scene]
            out[family] = summarise(resolve_family_path(family), 1 + max(indices) - min(indices), min(indices))
        except RedbenchError:  # a family file that has changed or gone: no summary
            continue
    return out


def scene_table(cells: pd.DataFrame, scene: str) -> Table:
    """Methods × metrics (median over repeats of ok cells); the best value of each column among the rankable
    rows (comparable and collision free) bold, with every value that ties it (``reporting.comparable``); a row
    that left the path, stalled or counted its library's failures says so beside its cells. A column no cell of
    the scene has (prismatic metrics on an all-revolute robot, the orientation error of a position task) is left
    out."""
    group = cells[cells.scene == scene]
    columns = [c for c in SCENE_COLUMNS if c[0] in group and group[c[0]].notna().any()]
    rows, values, ranked = [], [], []
    for label, g in sorted(group.groupby("label"), key=lambda kv: kv[0]):
        ok = g[g.status == "ok"]
        status = f"{len(ok)}/{len(g)} ok" if len(ok) < len(g) else f"{len(g)} ok"
        if ok.empty:
            rows.append([label, status + ": " + g.status.iloc[0]] + ["–"] * len(columns))
            values.append([None] * len(columns))
            ranked.append(False)
            continue
        med = [float(ok[col].median()) * scale for col, _, scale, _ in columns]
        values.append(med)
        ranked.append(bool(rankable(ok).all()))
        rows.append([label, "; ".join([status, *marks(g)])] + [fmt(v) for v in med])
    for j, (col, _, scale, lower) in enumerate(columns):
        margin = TIE_MARGINS.get(col)
        column = [v[j] if r else None for v, r in zip(values, ranked)]
        for i in tied_best(column, lower, None if margin is None else margin * scale, fmt):
            rows[i][2 + j] = f"**{rows[i][2 + j]}**"
    return Table(f"Scene {scene}: median over repeats; in bold the best of each column among the rows that finished, "
                 "stayed on the path, did not stall and did not collide, with every value within its practical margin "
                 "of it (0.1 mm of max error, 1 mm of clearance; elsewhere the same printed value; none where all "
                 "tie); rows off the path, stalled or with library failures are marked beside their cells and never "
                 "bold; * per-sample metric (depends on the sampling, compare within this scene only)",
                 ["method", "cells"] + [h for _, h, _, _ in columns], rows)


def _timing_conditions(timing: dict | None) -> str:
    if not timing:
        return "not recorded"
    text = (f"{timing['workers']} worker(s), load average {timing['load_average_1min']} on {timing['cpus']} "
            f"processors before the run")
    if "load_average_1min_after" in timing:
        text += f", {timing['load_average_1min_after']} at its end (its own workers included)"
    return text + ("; CONTENDED: step times may be inflated" if timing["contended"] else "; uncontended")


def knife_edge_blocks(cells: pd.DataFrame) -> list:
    """Per method, the cells whose perturbation probe (``running.robustness``: q0 and every obstacle moved by
    1e-9) flipped an outcome; their outcomes depend on the last bits of the arithmetic, so they are not held to the
    committed results and a machine with other kernels may print other outcomes for them."""
    marked = cells.knife_edge.astype(str).str.lower() if "knife_edge" in cells else pd.Series(dtype=str)
    if cells.empty or marked.isin(["true", "false"]).sum() == 0:
        return [Paragraph("No cell of this run was probed (the store predates the perturbation probe).")]
    probed = marked.isin(["true", "false"])
    _, moved = probe_flags(cells.knife_edge, cells.get("probe_max_dq", pd.Series(np.nan, index=cells.index)))
    diverged = pd.Series(moved, index=cells.index)
    rows = [[label, str(int(probed[g.index].sum())), str(int(marked[g.index].eq("true").sum())),
             str(int(diverged[g.index].sum()))]
            for label, g in sorted(cells.groupby("label"), key=lambda kv: kv[0])]
    blocks: list = [Table("Knife-edge cells per method: an outcome (status, collision count, executable as timed) "
                          "flipped when q0 and every obstacle moved by 1e-9 (rad or m); diverged: no outcome flipped "
                          f"but the probe's trajectory moved by more than {DIVERGED_DQ:g} (another way, whose "
                          "outcomes another machine may not share); the others are robust",
                          ["method", "cells probed", "knife-edge", "diverged"], rows)]
    edge = cells[marked.eq("true")].sort_values(["scene", "label", "repeat"])
    if not edge.empty:
        shown = edge.head(MAX_FAILURES_SHOWN)
        blocks.append(Table(f"The knife-edge cells ({len(edge)}"
                            + (f"; the first {MAX_FAILURES_SHOWN} shown, the export has all)" if len(edge) > len(shown)
                               else ")"), ["scene", "method", "repeat", "status", "collisions"],
                            [[r.scene, r.label, str(r.repeat), r.status,
                              "–" if pd.isna(r.collisions) else f"{r.collisions:g}"] for r in shown.itertuples()]))
    return blocks


def _kernel_note(arithmetic: dict | None) -> str:
    """The BLAS kernel family the run computed with, and whether it is the suite's fixed one."""
    if not arithmetic:
        return "; kernel family not recorded"
    kernels = ", ".join(arithmetic["kernels"]) or "unknown"
    return f"; kernels {kernels}" + ("" if arithmetic["fixed_family"] else
                                      " (NOT the suite's fixed family: last bits may differ from committed results)")


def _subset(env: dict) -> str:
    subset = env.get("subset")
    if not subset:
        return ""
    return (f"; A SUBSET: the latest run selected {subset['cells']} of the matrix's {subset['matrix_cells']} cells "
            f"with --only {subset['only']!r}")


def _producing_conditions(view: ResultsView) -> str:
    """The timing conditions of the runs that produced the stored cells (their step times), not of the last
    run, which may have run none of them."""
    runs = view.producing_runs()
    if not runs:
        return _timing_conditions(view.run["environment"].get("timing"))
    if len(runs) == 1:
        return _timing_conditions(runs[0]["environment"].get("timing"))
    return "; ".join(f"run {r['id']} ({r['cells']} cells): {_timing_conditions(r['environment'].get('timing'))}"
                     for r in runs)


def header_table(view: ResultsView, cells: pd.DataFrame) -> Table:
    env = view.run["environment"]
    libs = ", ".join(f"{k} {v}" for k, v in sorted(env["libraries"].items()) if v)
    blas = "; ".join(f"{b['internal_api']} {b['num_threads']} threads" for b in env.get("blas", [])) or "–"
    blas += _kernel_note(env.get("arithmetic"))
    failures = int((~cells.status.isin(["ok", "skipped"])).sum()) if not cells.empty else 0
    rows = [
        ["report date", dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")],
        ["run started", dt.datetime.fromtimestamp(view.run["started"], dt.UTC).strftime("%Y-%m-%d %H:%M UTC")],
        ["matrix", view.run["matrix"]],
        ["cells", f"{len(cells)} ({failures} not ok, {int((cells.status == 'skipped').sum())} skipped)"
                  + _subset(env)],
        ["CPU", f"{env['cpu']} ({env['cpus']} CPUs)"],
        ["Python", env["python"]],
        ["libraries", libs],
        ["BLAS", blas],
        ["git commit", f"{env['git_commit']}{' (dirty tree)' if env['git_dirty'] else ''}"],
        ["code version", env["code_version"]],
        ["timing conditions", _producing_conditions(view)],
        ["timed on", timing_machines(cells)],
    ]
    return Table("Run", ["what", "value"], rows)


def methods_table(view: ResultsView, cells: pd.DataFrame) -> Table:
    """Each method and parameter set with every parameter value it ran with and its origin
    (built-in, an installed distribution and version, or a plugin file and its hash)."""
    origins = view.run["environment"].get("methods", {})
    summaries = view.run["environment"].get("method_summaries", {})
    rows = []
    groups = cells.groupby(["label", "resolved_params", "method_origin"], sort=True)
    sets_per_label = groups.size().groupby(level=0).size()
    for (label, resolved, origin), g in groups:
        method = label.split(" ", 1)[0]
        rows.append([label, summaries.get(method, ""), resolved or "(not recorded)",
                     _used_on(g.scene) if sets_per_label[label] > 1 else "every scene of the row",
                     origin or origins.get(method, "(not recorded)")])
    return Table("Methods: what each does (and, for a peer, what it cannot express), every parameter value used "
                 "(defaults, the scene's and the matrix's) and where it came from; a row of the tables that ran with "
                 "other values on other scenes (a scene's own default, such as GPM's gain on the planar scenes) has "
                 "one line per set of values, with the scenes it was used on",
                 ["method", "what it is", "parameters used", "used on", "origin"], rows)


def _used_on(scenes: pd.Series, named: int = 4) -> str:
    """The scenes a set of parameter values was used on, a family's instances counted under its name."""
    unique = scenes.drop_duplicates()
    families = unique.map(family_of)
    parts = [name if (unique[families == name] == name).all() else f"{name} ({int((families == name).sum())} instances)"
             for name in sorted(set(families))]
    return ", ".join(parts[:named]) + (f" and {len(parts) - named} more" if len(parts) > named else "")


def departures_table(view: ResultsView) -> Table | None:
    """Per peer in the run, where its set-up departs from its library's documented defaults or examples, and
    why (the method's ``departures``, recorded with the run); None if no method declares any."""
    departures = view.run["environment"].get("method_departures", {})
    rows = [[method, item] for method in sorted(departures) for item in departures[method]]
    if not rows:
        return None
    return Table("Peers' set-up: where it departs from the library's own defaults and examples, and why",
                 ["method", "departure and reason"], rows)


def flags_paragraph(cells: pd.DataFrame) -> Paragraph | None:
    """How many finished cells are kept out of the rankings, and why (``reporting.comparable``); None if none."""
    ok = cells[cells.status == "ok"]
    off = int((ok["on_path"] == 0).sum()) if "on_path" in ok else 0
    stalled = int((ok["stalled"] == 1).sum()) if "stalled" in ok else 0
    library = sum(1 for d in ok.diagnostics if (d or {}).get("library_failures"))
    if not (off or stalled or library):
        return None
    return Paragraph(f"Of {len(ok)} finished cells, {off} left the path (max tracking error above 1 cm, or a pose "
                     f"task's orientation error above 50 mrad), {stalled} stalled (held still over 5 samples while "
                     f"the target moved) and {library} counted their library's own failures; the first two kinds are "
                     "shown, marked and never ranked best, the third is marked beside its row.")


def like_for_like_table(view: ResultsView, cells: pd.DataFrame) -> Table | None:
    """Where a method has a rule the peers lack (``Method.like_for_like``) and the run has both its default and
    its like-for-like row: the two rows' labels, their median max tracking error over the scenes both ran, and
    which comparison each answers; None where there is no such pair."""
    declared = view.run["environment"].get("method_like_for_like", {})
    rows = []
    for method, (params, sentence) in sorted(declared.items()):
        default = cells[(cells.method == method) & (cells.params == "{}")]
        like = cells[(cells.method == method) & (cells.param_dict.map(lambda d, p=params: d == p))]
        if default.empty or like.empty:
            continue
        scenes = sorted(set(default.scene) & set(like.scene))

        def median_error(g: pd.DataFrame, scenes=scenes) -> str:
            ok = g[g.scene.isin(scenes) & (g.status == "ok")]
            return fmt(float(ok.max_tracking_error_m.median()) * 1e3) if not ok.empty else "–"

        rows.append([method, like.label.iloc[0], str(len(scenes)), median_error(default), median_error(like),
                     sentence])
    if not rows:
        return None
    return Table("A built-in's default row and its like-for-like row, side by side (both are in the summary and the "
                 "per-scene tables): which comparison each answers",
                 ["method (default row)", "like-for-like row", "scenes", "median max error, default [mm]",
                  "median max error, like for like [mm]", "what each row answers"], rows)


def diagnostics_table(cells: pd.DataFrame) -> Table | None:
    """What the methods reported about their own runs (``Method.diagnostics``), per method and counter over the
    ok cells: how many cells reported it, its median, smallest and largest value; None if none reported."""
    values: dict[tuple[str, str], list[float]] = {}
    for label, reported in zip(cells.label, cells.diagnostics):
        for name, value in (reported or {}).items():
            values.setdefault((label, name), []).append(float(value))
    if not values:
        return None
    rows = [[label, name, str(len(v)), f"{np.median(v):.4g}", f"{min(v):.4g}", f"{max(v):.4g}"]
            for (label, name), v in sorted(values.items())]
    return Table("What each method reported about its own runs (Method.diagnostics: the method's own word, stored "
                 "beside the harness's metrics and never used as one)",
                 ["method", "counter", "cells", "median", "smallest", "largest"], rows)


APPENDIX = "appendix"  # the second file of a report with families: appendix.md and appendix.html


def _claims_blocks(view: ResultsView, spatial: list[str]) -> list:
    """The paper's claims, and the stepwise method's checks on the spatial scenes of the run."""
    blocks: list = [Heading("The paper's claims")]
    claims = evaluate_claims(view)
    if all(c.verdict == MISSING for c in claims):
        blocks.append(Paragraph("The paper's claims are judged on the paper's scenes, none of which this run has "
                                "(the `paper` matrix has them)."))
    else:
        blocks.append(Table("Claims of Yao, Zhao & Huang (2010), tested on this run",
                            ["#", "claim", "paper", "measured here", "verdict"],
                            [[str(c.number), c.statement, c.paper, c.measured, c.verdict] for c in claims]))
    checks = [c for c in spatial_checks(view, spatial) if c.verdict != MISSING]
    if checks:
        blocks.append(Heading("Beyond the paper: the stepwise method on spatial arms"))
        blocks.append(Table(
            "The stepwise method on spatial arms, one verdict per clause: with the analytic manifold it "
            "tracks the full pose exactly (≤ 1e-9 m and rad at every sample, harness FK); it keeps every "
            "link clear (coal) on this one scene, a single instance (the family drawn around the scene "
            "gives the rate over many); the numeric manifold follows the same path (max |Δq| ≤ 1e-8); "
            "per-step medians side by side, not judged",
            ["scene", "analytic manifold", "tracks exactly", "every link clear", "numeric vs analytic",
             "same path", "step time"],
            [[c.scene, c.tracking, c.exact, c.clear, c.same_path, c.same, c.step_times] for c in checks]))
    return blocks


def _failure_blocks(cells: pd.DataFrame) -> list:
    """The cells that did not finish ok (the first ``MAX_FAILURES_SHOWN``) and the knife-edge cells."""
    blocks: list = [Heading("Failures")]
    bad = cells[cells.status != "ok"].sort_values(["scene", "label", "repeat"])
    if bad.empty:
        blocks.append(Paragraph("Every cell finished ok."))
    else:
        shown = bad.head(MAX_FAILURES_SHOWN)
        blocks.append(Table(f"Cells that did not finish ok ({len(bad)}"
                            + (f"; the first {MAX_FAILURES_SHOWN} shown, the export has all)" if len(bad) > len(shown)
                               else ")"), ["scene", "method", "repeat", "status", "message"],
                            [[r.scene, r.label, str(r.repeat), r.status, r.message] for r in shown.itertuples()]))
    return [*blocks, Heading("Knife-edge cells"), *knife_edge_blocks(cells)]


def _figure_blocks(view: ResultsView, spatial: list[str], figdir: Path) -> list:
    """The paper's figures redrawn from the store, and three views of each spatial scene."""
    plan = [
        (lambda p: figures.configurations(view, "paper-s1", p, "paper-s1, stepwise: configurations (Fig. 6)"),
         "fig06_configurations_s1.png", "Configurations at every sample, S1 (paper Fig. 6)"),
        (lambda p: figures.joint_angles(view, "paper-s1", p), "fig07_joint_angles_s1.png",
         "Joint angles over time, S1 (paper Fig. 7)"),
        (lambda p: figures.dmin_and_h(view, "paper-s1", p), "fig08_dmin_h_s1.png",
         "d_min and H_v over time, S1 (paper Fig. 8)"),
        (lambda p: figures.configurations(view, "paper-s2", p, "paper-s2, stepwise: configurations (Fig. 9)"),
         "fig09_configurations_s2.png", "Configurations at every sample, S2 (paper Fig. 9)"),
        (lambda p: figures.velocities_side_by_side(view, ("paper-s2", "paper-s2-lambda40"), p),
         "fig10_11_velocities_s2.png", "Joint velocities at λ = 45 and λ = 40 (paper Figs 10, 11)"),
        (lambda p: figures.configurations(view, "window", p, "window, stepwise: configurations (Fig. 14)"),
         "fig14_configurations_window.png", "Configurations through the window (paper Fig. 14; reconstructed)"),
        (lambda p: figures.gpm_errors(view, p), "fig15_gpm_error.png",
         "GPM end-point error by sampling period (paper Fig. 15)"),
        (lambda p: figures.step_times(view, "paper-timing", p), "step_times_timing.png",
         "Per-step time by method, 200 parts (paper §5)"),
    ]
    for scene in spatial:
        plan.append((lambda p, scene=scene: figures.three_views(
            view, scene, p, f"{scene}, stepwise: the arm at {figures.SPATIAL_POSES} samples"),
            f"three_views_{scene}.png", f"{scene}: obstacles, path and the stepwise arm in three views"))
    blocks: list = [Heading("Figures")]
    for draw, name, caption in plan:
        path = draw(figdir / name)
        if path is not None:
            blocks.append(Figure(path, caption))
    return blocks


def build_report(directory: str | Path) -> tuple[Path, Path]:
    """Write report.md, report.html and figures/ in ``directory``; returns the two paths. A run with scene
    families gets a second file, appendix.md and appendix.html: report.md opens with its answers and holds one
    screen per family; the appendix every other table and figure. A run without families has no appendix (a
    stale one from an earlier report is removed)."""
    directory = Path(directory)
    view = ResultsView(directory)
    created = False  # a figures/ folder this call made, removed if the report is not written
    try:
        cells = view.cells
        if cells.empty:
            raise RedbenchError(f"{directory / 'results.sqlite'}: the latest run (matrix {view.run['matrix']!r}) has "
                                f"no cells; run a matrix that has cells first")
        figdir = directory / "figures"
        created = not figdir.exists()  # a report that fails removes a figures/ folder it made
        figdir.mkdir(exist_ok=True)
        doc = Document(f"redbench report: {view.run['matrix']}")
        singles = [scene for scene in sorted(cells.scene.unique()) if family_of(scene) == scene]
        compared = [s for s in singles if cells[cells.scene == s].label.nunique() > 1]  # a scene with a choice
        families = family_section(cells, figdir, family_summaries(cells), view.run["environment"].get("margins"),
                                  view)
        if compared or families.answers:  # the answers first; what they are read from follows
            doc.add(Heading("What this run shows"))
            if compared:
                doc.add(answers_table(cells, compared))
            if families.answers:
                doc.add(families.answers)
        doc.add(header_table(view, cells))
        if (directory / EXPLORER).is_file():
            doc.add(Link("The results explorer of this store (filters, sorting, every cell's series plotted, "
                         f"distributions per family or scene): {EXPLORER}, written by redbench explore DIR (run it "
                         "again where a copy of this folder has none)", EXPLORER))
        appendix_link = Link(f"The appendix ({APPENDIX}.md, {APPENDIX}.html): per family its strata, power, "
                             "knife-edge, sensitivity and best-achievable tables and figures; the methods' own "
                             "counters; the failed and knife-edge cells; the figures", f"{APPENDIX}.md",
                             f"{APPENDIX}.html")
        if families.summary:
            doc.add(appendix_link)
        spatial = [scene for scene in singles if figures.is_spatial(scene)]
        for block in [*_claims_blocks(view, spatial), *families.summary]:  # a family's screen before the details
            doc.add(block)

        doc.add(Heading("Summary"))
        doc.add(methods_table(view, cells))
        departures = departures_table(view)
        if departures is not None:
            doc.add(departures)
        # with families, the pooled summary is over the hand-made scenes; each family has its own below
        doc.add(summary_table(cells[cells.scene.isin(singles)] if families.summary and singles else cells))
        for block in (flags_paragraph(cells), like_for_like_table(view, cells)):
            if block is not None:
                doc.add(block)
        if singles:
            doc.add(Heading("Per scene"))
            for scene in singles:
                doc.add(scene_table(cells, scene))
        best = best_achievable_blocks(view, cells) + certified_blocks(view, cells)
        if best:
            doc.add(Heading("Best achievable"))
            for block in best:
                doc.add(block)
        appendix = Document(f"redbench report: {view.run['matrix']}, appendix") if families.summary else doc
        if families.summary:
            doc.add(appendix_link)
            appendix.add(Link("The report (report.md, report.html): what this run shows, the claims, the summary and "
                              "one screen per family", "report.md", "report.html"))
        for block in families.appendix:
            appendix.add(block)
        reported = diagnostics_table(cells[cells.status == "ok"])
        if reported:
            appendix.add(reported)
        for block in [*_failure_blocks(cells), *_figure_blocks(view, spatial, figdir)]:
            appendix.add(block)
        written = [("report", doc)] + ([(APPENDIX, appendix)] if appendix is not doc else [])
        for name, document in written:
            write_atomically(directory / f"{name}.md", lambda p, d=document: p.write_text(d.markdown(directory)))
            write_atomically(directory / f"{name}.html", lambda p, d=document: p.write_text(d.html()))
        if appendix is doc:
            for suffix in (".md", ".html"):
                (directory / f"{APPENDIX}{suffix}").unlink(missing_ok=True)
        created = False
        return directory / "report.md", directory / "report.html"
    finally:
        view.close()
        if created:
            shutil.rmtree(directory / "figures", ignore_errors=True)
