"""The paper's seven claims (shared/paper-notes.md), tested on stored results.

Each claim reads named cells of the paper matrix from a :class:`ResultsView` and returns the
paper's statement and figure, the figure measured here, and a verdict: ``holds``,
``does not hold``, ``undecided`` (measured, but its interval straddles the threshold) or ``not measured``
(a cell it needs is missing or not ok).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from redbench.reporting.comparable import TRACKING_MARGIN_M
from redbench.reporting.family_stats import EXACT_TRACKING_M, median_interval
from redbench.reporting.results_view import ResultsView
from redbench.running.metrics import FLOOR_MARGIN, RUNTIME_TIE, joint_velocities

HOLDS, FAILS, MISSING = "holds", "does not hold", "not measured"
UNDECIDED = "undecided"  # measured, but the interval straddles the claim's threshold
# claim 7b: a change of GPM's max tracking error smaller than TRACKING_MARGIN_M (0.1 mm) is a tie
STEPWISE_SCENES = ("paper-s1", "paper-s2", "paper-s2-lambda40", "window")


@dataclass(frozen=True)
class ClaimResult:
    number: str  # "1" … "7b": a claim read two ways gets two rows
    statement: str
    paper: str
    measured: str
    verdict: str


def _verdict(ok: bool) -> str:
    return HOLDS if ok else FAILS


def cell_name(cell) -> str:
    """A stored cell as ``scene/label#repeat``."""
    return f"{cell['scene']}/{cell['label']}#{cell['repeat']}"


def _stored_series(view: ResultsView, cells: list) -> tuple[list, str | None]:
    """The stored series of ``cells``, and None; or, where some have none (a matrix's ``series = N`` keeps
    only the first N), the message naming those cells."""
    series = [view.series(c.key) for c in cells]
    missing = [cell_name(c) for c, s in zip(cells, series) if s is None]
    return series, (f"no stored series for {', '.join(missing)}" if missing else None)


def claim_exact_tracking(view: ResultsView) -> ClaimResult:
    statement = "The stepwise method tracks the end point exactly at every sample."
    cells = [view.ok_cell(s, "stepwise") for s in STEPWISE_SCENES]
    if any(c is None for c in cells):
        wanted = ", ".join(f"{s}/stepwise" for s, c in zip(STEPWISE_SCENES, cells) if c is None)
        return ClaimResult("1", statement, "exact (Figs 6, 9, 14)", f"no ok cell {wanted} (the scene's own "
                                                                    "parameters)", MISSING)
    worst = max(c.max_tracking_error_m for c in cells)
    return ClaimResult("1", statement, "exact (Figs 6, 9, 14)",
                       f"largest end-point error over S1, S2 (λ 45, 40) and window: {worst * 1e3:.3g} mm",
                       _verdict(worst <= EXACT_TRACKING_M))


def claim_clearance(view: ResultsView) -> ClaimResult:
    statement = "The stepwise method keeps every link clear of the obstacle (d_min > r) in S1, S2 and the window task."
    parts, ok = [], True
    for scene in ("paper-s1", "paper-s2", "window"):
        c = view.ok_cell(scene, "stepwise")
        if c is None:
            return ClaimResult("2", statement, "collision free (Figs 8, 14)", f"{scene} missing", MISSING)
        ok &= c.min_clearance_m > 0 and c.collisions == 0
        parts.append(f"{scene}: min clearance {c.min_clearance_m * 1e3:.2f} mm, d_min {c.min_dmin_m * 1e3:.2f} mm")
    return ClaimResult("2", statement, "collision free (Figs 8, 14)", "; ".join(parts), _verdict(ok))


def claim_h_declines(view: ResultsView) -> ClaimResult:
    statement = "H_v keeps declining in S1."
    c = view.ok_cell("paper-s1", "stepwise")
    if c is None:
        return ClaimResult("3", statement, "declining (Fig. 8)", "paper-s1 stepwise missing", MISSING)
    (series,), missing = _stored_series(view, [c])
    if missing:
        return ClaimResult("3", statement, "declining (Fig. 8)", missing, MISSING)
    rises = int(np.count_nonzero(np.diff(series.h) > 1e-12))
    return ClaimResult("3", statement, "declining (Fig. 8)",
                       f"H_v from {series.h[0]:.3g} to {series.h[-1]:.3g}; rises at {rises} of "
                       f"{len(series.h) - 1} steps (min {series.h.min():.3g})", _verdict(rises == 0))


def claim_lambda(view: ResultsView) -> ClaimResult:
    statement = "Lowering λ from 45 to 40 in S2 reduces joint-velocity fluctuation."
    a, b = view.ok_cell("paper-s2", "stepwise"), view.ok_cell("paper-s2-lambda40", "stepwise")
    if a is None or b is None:
        wanted = ", ".join(n for n, c in (("paper-s2/stepwise", a), ("paper-s2-lambda40/stepwise", b)) if c is None)
        return ClaimResult("4", statement, "smaller (Figs 10, 11)", f"no ok cell {wanted}", MISSING)
    return ClaimResult("4", statement, "smaller (Figs 10, 11)",
                       f"largest joint-velocity jump {a.velocity_fluctuation:.3g} rad/s at λ = 45, "
                       f"{b.velocity_fluctuation:.3g} rad/s at λ = 40",
                       _verdict(b.velocity_fluctuation < a.velocity_fluctuation))


def claim_gpm_period(view: ResultsView) -> ClaimResult:
    statement = ("GPM accumulates end-point error, and a smaller sampling period gives a larger accumulated "
                 "error (forward Euler predicts the opposite).")
    cells = {p: view.ok_cell("paper-gpm", "gpm-adaptive", period=p, psi=-1.0) for p in (0.01, 0.005, 0.001)}
    if any(c is None for c in cells.values()):
        wanted = ", ".join(f"paper-gpm/gpm-adaptive {{period: {p}, psi: -1.0}}" for p, c in cells.items() if c is None)
        return ClaimResult("5", statement, "error grows (Fig. 15)", f"no ok cell {wanted}", MISSING)
    stored, missing = _stored_series(view, list(cells.values()))
    if missing:
        return ClaimResult("5", statement, "error grows (Fig. 15)", missing, MISSING)
    finals = {}
    growing = True
    for p, s in zip(cells, stored):
        err = np.linalg.norm(s.end_point - s.target, axis=1)
        finals[p] = err[-1]
        growing &= err[-1] > err[len(err) // 2] > 0
    measured = ", ".join(f"{p * 1e3:g} ms: final error {finals[p] * 1e3:.3g} mm" for p in sorted(finals, reverse=True))
    smaller_worse = finals[0.001] > finals[0.005] > finals[0.01]
    return ClaimResult("5", statement, "error grows; larger at smaller periods (Fig. 15)",
                       measured + ("; the error grows along the path" if growing else "; the error does not grow"),
                       _verdict(growing and smaller_worse))


def _corrections(cell) -> str:
    count = cell.diagnostics.get("corrections") if cell is not None else None
    return "corrections not reported" if count is None else f"{count:.0f} corrections in {cell.steps:.0f} samples"


PERF_FILE = "perf.json"  # ``redbench perf paper-timing --json DIR/perf.json``: the interleaved figures claim 6 reads
CLAIM6_METHODS = ("stepwise", "gpm-adaptive", "gpm-improved")


def perf_figures(view: ResultsView, scene: str) -> tuple[dict | None, str]:
    """The ``redbench perf`` figures of ``scene`` stored beside the results (``PERF_FILE``), and why not."""
    path = view.directory / PERF_FILE
    if not path.is_file():
        return None, f"no {PERF_FILE} beside the results (redbench perf {scene} --json {path})"
    record = json.loads(path.read_text())
    if record.get("code_version") != view.run["code_version"]:
        return None, (f"{PERF_FILE} timed code {record.get('code_version')}, the latest run is code "
                      f"{view.run['code_version']}: rerun redbench perf {scene} --json {path}")
    for figures in record.get("scenes", []):
        if figures["scene"] == scene:
            return figures, ""
    return None, f"{PERF_FILE} has no figures for {scene}"


def _interleaved_runtime(view: ResultsView) -> tuple[str, str]:
    """Claim 6 on ``redbench perf``'s interleaved per-step medians (thread CPU time), judged only where
    every method is within ``FLOOR_MARGIN`` of its lean floor; the floors' own ratio beside it."""
    figures, why = perf_figures(view, "paper-timing")
    if figures is None:
        return f"not judged: {why}", MISSING
    methods, floors, ratios = figures["methods"], figures["floors"], figures["ratios"]
    absent = [m for m in CLAIM6_METHODS if m not in methods or m not in floors]
    if absent:
        return f"not judged: {PERF_FILE} has no method and floor figures for {', '.join(absent)}", MISSING
    over_floor = {m: ratios[f"{m} / floor (cpu)"] for m in CLAIM6_METHODS}
    cpu = {m: methods[m]["cpu_median_us"] for m in CLAIM6_METHODS}
    floor_cpu = {m: floors[m]["cpu_median_us"] for m in CLAIM6_METHODS}
    r_gpm, r_imp = cpu["stepwise"] / cpu["gpm-adaptive"], cpu["stepwise"] / cpu["gpm-improved"]
    text = (f"interleaved per-step medians, thread CPU time ({figures['samples'] - 1} steps × "
            f"{methods['stepwise']['steps'] // max(1, figures['samples'] - 1)} rounds): stepwise "
            f"{cpu['stepwise']:.1f} µs, GPM (Eq. 1) {cpu['gpm-adaptive']:.1f} µs, improved GPM "
            f"{cpu['gpm-improved']:.1f} µs: stepwise/GPM {r_gpm:.2f}, stepwise/improved {r_imp:.2f}; each over its "
            f"lean floor " + ", ".join(f"{m} {over_floor[m]:.2f}×" for m in CLAIM6_METHODS)
            + f"; the floors' own ratios {floor_cpu['stepwise'] / floor_cpu['gpm-adaptive']:.2f} and "
            f"{floor_cpu['stepwise'] / floor_cpu['gpm-improved']:.2f}")
    slow = [m for m in CLAIM6_METHODS if over_floor[m] > FLOOR_MARGIN]
    if slow:
        return (text + f"; not judged: {', '.join(slow)} above {FLOOR_MARGIN}× its floor, so the ratio would "
                       "measure code, not algorithms"), MISSING
    intervals = {other: _round_ratio_interval(methods, other) for other in ("gpm-adaptive", "gpm-improved")}
    if any(i is None for i in intervals.values()):
        return text + f"; not judged: {PERF_FILE} has no per-round medians (rerun redbench perf)", MISSING
    if any(np.isnan(i[1]) or np.isnan(i[2]) for i in intervals.values()):
        return text + "; not judged: too few interleaved rounds for a 95 % interval (6 at least)", MISSING
    text += "; over the interleaved rounds, the median per-round ratio with its 95 % order-statistic interval: " + \
        ", ".join(f"stepwise/{o} {m:.2f} [{lo:.2f}, {hi:.2f}]" for o, (m, lo, hi) in intervals.items())
    text += f" (a ratio within {RUNTIME_TIE:.0%} of 1 is a tie)"
    if all(hi < 1 - RUNTIME_TIE for _, _, hi in intervals.values()):
        return text, HOLDS
    if any(lo >= 1 - RUNTIME_TIE for _, lo, _ in intervals.values()):
        return text, FAILS
    return text + ": an interval reaches into the tie band", UNDECIDED


def _round_ratio_interval(methods: dict, other: str) -> tuple[float, float, float] | None:
    """Per interleaved round, the ratio of stepwise's CPU median to ``other``'s in the same round; their median and
    its order-statistic 95 % interval (``family_stats.median_interval``); None without per-round figures."""
    mine, theirs = methods["stepwise"].get("round_cpu_medians_us"), methods[other].get("round_cpu_medians_us")
    if not mine or not theirs or len(mine) != len(theirs):
        return None
    return median_interval(np.asarray(mine) / np.asarray(theirs))


def claim_runtime(view: ResultsView) -> ClaimResult:
    statement = ("Runtime for 200 parts: stepwise 0.235 s, GPM 0.328 s, improved GPM (0.1 mm) 0.623 s; judged with "
                 "the improved GPM at a tolerance where it corrects at every sample, as its 1.9× GPM runtime implies "
                 "(paper-timing.toml says why), on redbench perf's interleaved CPU-time medians of methods within "
                 f"{FLOOR_MARGIN}× of their lean floors")
    paper = "stepwise/GPM 0.72, stepwise/improved 0.38 (MATLAB, 2 GHz)"
    cells = {m: view.ok_cell("paper-timing", m) for m in CLAIM6_METHODS}
    if any(c is None for c in cells.values()):
        wanted = ", ".join(f"paper-timing/{m}" for m, c in cells.items() if c is None)
        return ClaimResult("6", statement, paper, f"no ok cell {wanted}", MISSING)
    at_paper = view.ok_cell("paper-timing", "gpm-improved", tolerance=1e-4)
    t = {m: c.total_s for m, c in cells.items()}
    tolerance = json.loads(cells["gpm-improved"].resolved_params or "{}").get("tolerance")
    shown_tolerance = "an unrecorded tolerance" if tolerance is None else f"{tolerance * 1e3:.2g} mm"
    improved = cells["gpm-improved"]
    corrected = improved.diagnostics.get("corrections", 0) > 0
    verdict_text, verdict = _interleaved_runtime(view)
    measured = (f"Verdict on {verdict_text}. The harness's cells, for reference (sum of per-step wall medians, one "
                f"run each): stepwise {t['stepwise'] * 1e3:.2f} ms, GPM (Eq. 1) {t['gpm-adaptive'] * 1e3:.2f} ms, "
                f"improved GPM {t['gpm-improved'] * 1e3:.2f} ms at {shown_tolerance} ({_corrections(improved)}): "
                f"stepwise/GPM {t['stepwise'] / t['gpm-adaptive']:.2f}, stepwise/improved "
                f"{t['stepwise'] / t['gpm-improved']:.2f}")
    if at_paper is not None:
        measured += (f"; at the paper's 0.1 mm: {_corrections(at_paper)}, {at_paper.total_s * 1e3:.2f} ms "
                     f"(improved/GPM {at_paper.total_s / t['gpm-adaptive']:.2f})")
    if not corrected:
        return ClaimResult("6", statement, paper, measured + "; the improved GPM made no correction", MISSING)
    return ClaimResult("6", statement, paper, measured, verdict)


def _k_cells(view: ResultsView, scene: str, method: str, ks) -> list | None:
    cells = [view.ok_cell(scene, method, k=k) for k in ks]
    return None if any(c is None for c in cells) else cells


def claim_scale_factor_literal(view: ResultsView) -> ClaimResult:
    statement = ("The scale factor k affects only the redundant joint's velocity (read literally: θ2, θ3 unchanged "
                 "by k; fails by construction on a 1-D manifold, where they are functions of θ1 and the target)")
    cells = _k_cells(view, "paper-s2", "stepwise", (0.001, 0.006))
    if cells is None:
        return ClaimResult("7a", statement, "only θ1 (§6)", "paper-s2 stepwise k sweep missing", MISSING)
    stored, missing = _stored_series(view, cells)
    if missing:
        return ClaimResult("7a", statement, "only θ1 (§6)", missing, MISSING)
    qd = [joint_velocities(s) for s in stored]
    change = np.abs(qd[0] - qd[1]).max(axis=0)
    names = ", ".join(f"θ{j + 1} {change[j]:.3g}" for j in range(len(change)))
    others = change[1:].max()
    return ClaimResult("7a", statement, "only θ1 (§6)",
                       f"largest change of joint velocity between k = 0.001 and 0.006 (rad/s): {names}",
                       _verdict(others <= 1e-9 * max(1.0, change[0])))


def claim_scale_factor_tracking(view: ResultsView) -> ClaimResult:
    statement = ("k enters only the θs update, never the tracking, while GPM's k moves every joint and changes its "
                 "tracking error (the reading the paper's argument, easier tuning than GPM, needs)")
    paper = "tuning k is easier than in GPM (§6)"
    stepwise = [c for scene in ("paper-s1", "paper-s2") for c in (_k_cells(view, scene, "stepwise",
                                                                          (0.001, 0.006)) or [None])]
    gpm = {scene: _k_cells(view, scene, "gpm", (-1e-4, -1e-3)) for scene in ("window", "paper-s1")}
    if any(c is None for c in stepwise) or any(v is None for v in gpm.values()):
        return ClaimResult("7b", statement, paper, "stepwise or GPM k sweeps missing", MISSING)
    worst = max(c.max_tracking_error_m for c in stepwise)
    changes = {scene: (a.max_tracking_error_m, b.max_tracking_error_m) for scene, (a, b) in gpm.items()}
    moved = [scene for scene, (a, b) in changes.items() if abs(b - a) >= TRACKING_MARGIN_M]
    gpm_text = "; ".join(f"{scene}: {a * 1e3:.3g} → {b * 1e3:.3g} mm"
                         + ("" if scene in moved else f" (a tie: under the {TRACKING_MARGIN_M * 1e3:g} mm margin)")
                         for scene, (a, b) in changes.items())
    return ClaimResult("7b", statement, paper,
                       f"stepwise max end-point error over k = 0.001, 0.006 on S1 and S2: {worst * 1e3:.3g} mm; "
                       f"GPM max end-point error for k = −1e-4 → −1e-3: {gpm_text}; judged on the tracking clause "
                       "only: easier tuning itself (say, the range of gains that keep a method clear and on the path) "
                       "is not measured",
                       _verdict(worst <= EXACT_TRACKING_M and bool(moved)))


CLAIMS = (claim_exact_tracking, claim_clearance, claim_h_declines, claim_lambda, claim_gpm_period, claim_runtime,
          claim_scale_factor_literal, claim_scale_factor_tracking)


def evaluate_claims(view: ResultsView) -> list[ClaimResult]:
    return [claim(view) for claim in CLAIMS]
