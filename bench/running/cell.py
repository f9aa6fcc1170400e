"""Run one matrix cell: the function every executor calls (picklable inputs and outputs).

The cell's method runs once (the warm-up, whose configurations are the result), then
``timing_repeats`` more times; every repeat must give the same configurations (else the cell
fails as non-deterministic), and the step times stored are the per-step medians over the
timed repeats (the warm-up's if there are none). The harness then computes, at every sample,
the FK end point, d_min, clearance, H_v and contacts with its own Pinocchio and coal data.
Last, the perturbation probe (``running.robustness``) runs the method once more from a q0 moved by
1e-9 and records whether an outcome flipped (a knife-edge cell).
"""

from __future__ import annotations

import math
import time
import traceback
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from redbench.errors import MethodFailure, RedbenchError
from redbench.problem.fingerprint import changed_parts, problem_fingerprint
from redbench.problem.instance_names import family_of
from redbench.running.author_frames import author_frames
from redbench.running.library_logs import LibraryLogCount, quiet_library_logs
from redbench.running.matrix import Cell
from redbench.running.metrics import Series, compute_metrics
from redbench.running.robustness import perturbation, probe_record
from redbench.running.timed_on import timed_on

PLUGIN_CODE = "in plugin code at"  # marks a crashed cell's message: raised in a plugin's own files (file:line)


class CellTimeout(RedbenchError):
    """A cell ran past its time limit."""


@dataclass
class CellResult:
    """What a finished cell stores: status is ok, failed, timeout, skipped or crashed."""

    key: str
    status: str
    message: str
    metrics: dict | None
    series: Series | None
    wall_s: float
    diagnostics: dict | None = None  # reported by the method about itself (Method.diagnostics)
    timed_on: dict | None = None  # the worker's host, CPU, processors and calibration (timed_on.timed_on)
    robustness: dict | None = None  # the perturbation probe (running.robustness.probe_record)


def _simulate_with_deadline(problem, method, deadline: float | None):
    from redbench.running.simulate import simulate

    if deadline is None:
        return simulate(problem, method)
    original = method.step

    def guarded(target, t, dt):
        if time.monotonic() > deadline:
            raise CellTimeout(f"cell exceeded its time limit at t = {t:.4g} s")
        return original(target, t, dt)

    method.step = guarded
    return simulate(problem, method)


def harness_series(problem, trajectory, step_s: np.ndarray) -> Series:
    """The harness's measurements at every sample (same FK and distances for every method): one
    coal distance pass per sample (``computeDistances``, whose forward kinematics also place the
    task frame) gives d_min, clearance and contacts; H_v (Eq. 5) for all samples at once."""
    ev = problem.distances()
    frame = problem.robot.task_frame_id
    n = len(trajectory.q)
    end = np.empty((n, 3))
    targets = trajectory.samples.rotations if problem.task_space == "pose" else None
    rotation = np.empty((3, 3))
    orientation_error = None if targets is None else np.empty(n)
    d_min, clearance, contacts = np.empty(n), np.empty(n), np.empty(n, dtype=int)
    for i, q in enumerate(trajectory.q):
        d_min[i], clearance[i], contacts[i] = ev.measure(q, frame, end[i], None if targets is None else rotation)
        if targets is not None:
            orientation_error[i] = rotation_angle(targets[i].T @ rotation)
    crit = problem.criterion
    h = np.where(d_min <= crit.lam, crit.k_p * (d_min - crit.lam) ** 2, 0.0)
    return Series(t=trajectory.samples.times.copy(), q=trajectory.q.copy(), target=trajectory.samples.points.copy(),
                  end_point=end, d_min=d_min, clearance=clearance, h=h, contacts=contacts, step_s=step_s,
                  orientation_error=orientation_error)


def rotation_angle(rotation: np.ndarray) -> float:
    """The angle (rad) of a rotation matrix, ``‖log3(R)‖``: for ``R = R_dᵀ R_fk`` the orientation
    error between the target and the frame, accurate near 0 (unlike ``arccos((tr R − 1)/2)``)."""
    return float(np.linalg.norm(pin.log3(rotation)))


def _diagnostics(method) -> dict:
    """The method's own counters, kept only where they are finite numbers."""
    try:
        reported = dict(method.diagnostics() or {})
    except Exception as exc:  # a broken diagnostics() is the method's, not the cell's, problem
        return {"error": f"{type(exc).__name__}: {exc}"}
    return {str(k): float(v) for k, v in reported.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)}


PROBLEM_CACHE_SIZE = 8  # problems a worker keeps: a family instance's cells (one per method) load it once
_problems: OrderedDict[tuple[str, str], tuple[object, dict]] = OrderedDict()
_method_classes: dict[str, type] = {}


def reference_problem(cell: Cell):
    """``(problem, fingerprint)``: the harness's own problem for the cell's scene, loaded once per process and
    scene content (``cell.scene_digest``) and reused while its fingerprint is the one it was loaded with (the
    harness hands methods private copies only, so a changed fingerprint means a defect: it is loaded afresh)."""
    from redbench.problem.catalog import load_problem

    key = (cell.scene_path, cell.scene_digest)
    if cell.scene_digest and key in _problems:
        problem, fingerprint = _problems[key]
        if problem_fingerprint(problem) == fingerprint:
            _problems.move_to_end(key)
            return problem, fingerprint
    problem = load_problem(cell.scene_path)
    fingerprint = problem_fingerprint(problem)
    if cell.scene_digest:
        _problems[key] = (problem, fingerprint)
        while len(_problems) > PROBLEM_CACHE_SIZE:
            _problems.popitem(last=False)
    return problem, fingerprint


def method_class(cell: Cell) -> type:
    """The cell's method class: from its plugin files, or the installed entry point (found once per process:
    a module, once imported, is not imported again, so the lookup cannot change within a process)."""
    from redbench.method.registry import get_method, load_plugin_file

    if cell.plugins:
        plugins = {}
        for plugin in cell.plugins:
            plugins.update(load_plugin_file(plugin))
        return get_method(cell.method, plugins)
    if cell.method not in _method_classes:
        _method_classes[cell.method] = get_method(cell.method)
    return _method_classes[cell.method]


def run_cells(cells: tuple[Cell, ...], timeout: float | None = None) -> list[CellResult]:
    """:func:`run_cell` for each of several cells in turn (one Dask task carries a batch)."""
    return [run_cell(cell, timeout) for cell in cells]


def non_finite_metrics(metrics: dict) -> list[str]:
    """The names of the metrics that are not finite numbers."""
    return [name for name, value in metrics.items() if value is None or not math.isfinite(value)]


def measured(problem, trajectory, step_s: np.ndarray, probe: bool = False) -> tuple[Series, dict]:
    """The harness's series of a run and its metrics (a non-finite metric is left for the caller to refuse); the
    time-optimal duration refined on a hand-made scene, on the first grid on a family instance, and none for the
    perturbation ``probe`` (it compares outcomes only: ``running.robustness.OUTCOMES``)."""
    series = harness_series(problem, trajectory, step_s)
    duration = "none" if probe else "refined" if family_of(problem.name) == problem.name else "first grid"
    with np.errstate(over="ignore", invalid="ignore"):
        return series, compute_metrics(series, problem.robot.prismatic, problem.limits, duration)


def _probe(reference, make, deadline: float | None) -> tuple[str, dict | None, np.ndarray | None]:
    """The perturbation probe (``running.robustness``): the method run from the perturbed q0, measured by the
    harness. Returns ``(status, metrics, q)``; never raises for the method's failure."""
    lower, upper = reference.robot.q_lower, reference.robot.q_upper
    problem = reference.perturbed(*perturbation(reference.q0, lower, upper))
    try:
        trajectory = _simulate_with_deadline(problem.private_copy(), make(), deadline)
        _, metrics = measured(problem, trajectory, np.zeros(len(trajectory.q)), probe=True)
    except CellTimeout:
        return "timeout", None, None
    except (MethodFailure, RedbenchError, ValueError, np.linalg.LinAlgError):
        return "failed", None, None
    except Exception:  # noqa: BLE001  (the nominal run decides whether the cell crashed)
        return "crashed", None, None
    return ("failed", None, None) if non_finite_metrics(metrics) else ("ok", metrics, trajectory.q)


def run_cell(cell: Cell, timeout: float | None = None) -> CellResult:
    """Run one cell to a :class:`CellResult`; never raises for a method's failure.

    The harness keeps the problem it loaded and hands every run of the method a private copy
    (``Problem.private_copy``): the measurements use the harness's own robot, geometry and
    criterion, whatever a method does to its copy; a method that changed its copy fails the cell,
    naming what it changed. A non-finite metric fails the cell too, naming the metric. An ok or failed
    cell then gets the perturbation probe (``running.robustness``): its record says whether the cell is
    knife-edge."""
    start = time.monotonic()
    deadline = start + timeout if timeout else None
    quiet_library_logs()
    result, probe_inputs = _nominal(cell, timeout, deadline, start)
    if probe_inputs is not None and result.status in ("ok", "failed"):
        reference, make, q = probe_inputs
        status, metrics, probe_q = _probe(reference, make, deadline)
        result.robustness = probe_record(result.status, result.metrics, q, status, metrics, probe_q)
        result.wall_s = time.monotonic() - start
    return result


def _nominal(cell: Cell, timeout: float | None, deadline: float | None, start: float):
    """The cell's own runs: ``(result, (reference, make, q) or None)``, the second what the probe needs."""
    wall = lambda: time.monotonic() - start  # noqa: E731
    failed = lambda message: CellResult(cell.key, "failed", message, None, None, wall())  # noqa: E731
    probe_inputs, cls = None, None
    try:
        reference, pristine = reference_problem(cell)
        params = cell.resolved_params or {**reference.method_defaults(cell.method), **cell.params}
        cls = method_class(cell)
        make = lambda: cls(**params)  # noqa: E731
        method = make()
        reason = type(method).cannot_run(reference.private_copy())
        if reason:
            return CellResult(cell.key, "skipped", reason, None, None, wall()), None
        probe_inputs = (reference, make, None)
        timed = []
        trajectory = None
        logged = LibraryLogCount()  # the libraries' warnings during the first run (the result's), counted
        for run in range(1 + cell.timing_repeats):
            handed = reference.private_copy()
            if run == 0:
                with logged:
                    again = _simulate_with_deadline(handed, method, deadline)
            else:
                again = _simulate_with_deadline(handed, make(), deadline)
            changed = changed_parts(pristine, problem_fingerprint(handed))
            if changed:
                return failed(f"the method changed the problem it was handed: {', '.join(changed)}"), None
            if trajectory is None:
                trajectory, diagnostics = again, _diagnostics(method)
                if logged.count:
                    diagnostics["library_log_warnings"] = float(logged.count)
                continue
            if not np.array_equal(again.q, trajectory.q):
                return failed("non-deterministic: a timing repeat gave other configurations"), None
            timed.append(again.step_seconds)
        step_s = np.median(np.array(timed), axis=0) if timed else trajectory.step_seconds
        series, metrics = measured(reference, trajectory, step_s)
        metrics["timed_runs"] = len(timed)
        bad = non_finite_metrics(metrics)
        if bad:
            return failed(f"non-finite metric(s): {', '.join(f'{m} = {metrics[m]}' for m in bad)}"), probe_inputs
        return (CellResult(cell.key, "ok", "", metrics, series, wall(), diagnostics, timed_on()),
                (reference, make, trajectory.q))
    except CellTimeout as exc:
        return CellResult(cell.key, "timeout", f"{exc} (limit {timeout:g} s)", None, None, wall()), None
    except (MethodFailure, RedbenchError) as exc:  # the method's declared failure, or the suite's refusal
        return failed(f"{type(exc).__name__}: {exc}"), probe_inputs
    except Exception as exc:  # a bug: a crashed cell, never a crashed run
        mine = author_frames(exc, cls, cell.plugins)
        if mine:  # raised in a plugin's own code: the author's line, counted apart by the run
            return CellResult(cell.key, "crashed", f"{type(exc).__name__}: {exc} | {PLUGIN_CODE} {mine}", None,
                              None, wall()), None
        if isinstance(exc, (ValueError, np.linalg.LinAlgError)):  # a built-in's numerical failure
            return failed(f"{type(exc).__name__}: {exc}"), probe_inputs
        last = traceback.format_exc().strip().splitlines()[-3:]
        return CellResult(cell.key, "crashed", f"{type(exc).__name__}: {exc} | {' / '.join(last)}", None, None,
                          wall()), None
