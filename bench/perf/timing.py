"""``redbench perf``: per-step time of every method against its lean floor, measured in one process.

For each scene: every method (at the scene's defaults) and its floor (``floors.py``: the algorithm on
Pinocchio, coal, numpy and qpsolvers alone, reading the problem as plain arrays) run the scene's path;
a floor is timed only if its trajectory equals the method's to 1e-9 (the same work). Then ``rounds``
passes, each running every method and floor once in turn (A B A B …, so drift hits all alike), after
one warm-up pass. A step's time is read twice around ``step()``: wall time (``time.perf_counter_ns``,
as in the harness) and the thread's CPU time (``time.thread_time_ns``), which a loaded machine does
not inflate with other processes' turns. Reported: median and p90 per step over all timed steps,
method / floor (wall and CPU), stepwise over the GPMs, the harness's measurement cost and the store's
write cost per sample.
"""

from __future__ import annotations

import json
import math
import tempfile
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from redbench.method.registry import discover_methods, make_method
from redbench.perf.floors import floor_cannot_run, floor_for, floor_trajectory
from redbench.perf.plain import lean_inputs
from redbench.problem.catalog import load_problem
from redbench.running.cell import CellResult, harness_series
from redbench.running.matrix import Cell
from redbench.running.metrics import FLOOR_MARGIN, compute_metrics
from redbench.running.simulate import simulate
from redbench.running.store import Store
from redbench.running.timed_on import timed_on
from redbench.running.version import code_version

DEFAULT_SCENES = ("paper-timing", "panda-spheres")
BUILT_IN = ("stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp")
# the QP IK is timed with the fixed 10 ms sub-steps that its lean floor writes out and the pink peer shares (its
# default corrected rule takes a sample in one QP and corrections; its cost against drake-ik is in the reports)
TIMED_PARAMS = {"qp": {"substep_rule": "fixed"}}


def _timed_method(name: str, problem):
    """The method as ``redbench perf`` times it: its defaults, with ``TIMED_PARAMS``."""
    return make_method(name, problem, **TIMED_PARAMS.get(name, {}))
SAME_WORK_TOLERANCE = 1e-9
PINK_CLOSEST = 4  # pink's barrier over the 4 closest pairs: the same trajectory as every pair (tests/test_peers.py)
PINK_SETUPS = {"pink (barriers)": {"barriers": True}, f"pink ({PINK_CLOSEST} closest pairs)":
               {"barriers": True, "closest_pairs": PINK_CLOSEST}, "pink (no barriers)": {"barriers": False}}
PINK_LABELS = tuple(PINK_SETUPS)


@dataclass
class Timed:
    """Per-step figures (µs) over every timed step: wall-clock median and p90, thread CPU median."""

    median_us: float
    p90_us: float
    steps: int
    cpu_median_us: float = float("nan")
    round_cpu_medians_us: list[float] = field(default_factory=list)  # per interleaved round: its steps' CPU median


@dataclass
class SceneFigures:
    scene: str
    samples: int
    pairs: int
    methods: dict[str, Timed] = field(default_factory=dict)
    floors: dict[str, Timed] = field(default_factory=dict)
    floor_notes: dict[str, str] = field(default_factory=dict)
    ratios: dict[str, float] = field(default_factory=dict)
    harness_us_per_sample: float = 0.0
    store_us_per_sample: float = 0.0


def _timed_calls(step, calls) -> tuple[list[int], list[int]]:
    """(wall ns, thread CPU ns) inside each ``step(*args)`` for ``args`` in ``calls``: the harness's loop,
    without its checks."""
    wall, cpu = [], []
    for args in calls:
        c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
        step(*args)
        w1, c1 = time.perf_counter_ns(), time.thread_time_ns()
        wall.append(w1 - w0)
        cpu.append(c1 - c0)
    return wall, cpu


def _step_times(problem, stepper, samples) -> tuple[list[int], list[int]]:
    """One run of a method along ``samples`` (:func:`_timed_calls` of its ``step(target, t, dt)``)."""
    stepper.reset(problem, np.array(problem.q0, float))
    times = samples.times
    calls = [(problem.sample_target(samples, k), float(times[k]), float(times[k] - times[k - 1]))
             for k in range(1, len(samples))]
    return _timed_calls(stepper.step, calls)


def _floor_step_times(inputs, floor) -> tuple[list[int], list[int]]:
    """One run of a floor along its plain inputs (:func:`_timed_calls` of its ``step(target, dt)``)."""
    floor.reset(inputs)
    times = inputs.times
    return _timed_calls(floor.step, [(inputs.targets[k], float(times[k] - times[k - 1])) for k in range(1, len(times))])


def _summary(wall: list[int], cpu: list[int]) -> Timed:
    values = np.array(wall) * 1e-3
    return Timed(float(np.median(values)), float(np.percentile(values, 90)), len(values),
                 float(np.median(np.array(cpu) * 1e-3)))


def _harness_and_store_cost(problem, trajectory, repeats: int = 5) -> tuple[float, float]:
    """µs per sample of the harness's measurements (FK, distances, d_min, H_v, contacts) and of
    writing the cell (metrics and series) to a store."""
    n = len(trajectory.q)
    start = time.perf_counter()
    for _ in range(repeats):
        series = harness_series(problem, trajectory, trajectory.step_seconds)
    harness = (time.perf_counter() - start) / repeats / n * 1e6
    metrics = compute_metrics(series, problem.robot.prismatic)
    with tempfile.TemporaryDirectory() as folder:
        store = Store(folder)
        cells = [Cell(problem.name, str(problem.scene.path), "perf", {}, r, 0, f"perf-{r}") for r in range(repeats)]
        run_id = store.start_run(type("M", (), {"name": "perf", "path": "perf"})(), {"code_version": "perf"},
                                 tuple(cells))
        start = time.perf_counter()
        for cell in cells:
            store.write(run_id, cell, CellResult(cell.key, "ok", "", metrics, series, 0.0), "perf")
        write = (time.perf_counter() - start) / repeats / n * 1e6
        store.close()
    return harness, write


def measure_scene(scene: str, methods: tuple[str, ...] = BUILT_IN, rounds: int = 20) -> SceneFigures:
    problem = load_problem(scene)
    samples = problem.samples
    inputs = lean_inputs(problem)
    known, _ = discover_methods()
    figures = SceneFigures(scene, len(samples), len(problem.distance_model.pair_offsets))
    contestants: list[tuple[str, callable]] = []  # (label, one timed run → (wall, cpu))
    for name in methods:
        if name not in known or known[name].cannot_run(problem):
            continue
        contestants.append((name, lambda name=name: _step_times(problem, _timed_method(name, problem), samples)))
        floor = floor_for(_timed_method(name, problem))
        reason = "no floor for this method" if floor is None else floor_cannot_run(floor, problem, inputs)
        if reason is not None:
            figures.floor_notes[name] = reason
            continue
        reference = simulate(problem, _timed_method(name, problem)).q
        try:
            got = floor_trajectory(inputs, floor)
            gap = float(np.abs(got - reference).max())
        except RuntimeError as exc:  # the floor failed where the method did not
            figures.floor_notes[name] = f"floor failed: {exc} (not timed)"
            continue
        if not gap <= SAME_WORK_TOLERANCE:
            figures.floor_notes[name] = f"floor differs from the method by {gap:.3g} (not timed)"
            continue
        figures.floor_notes[name] = f"same trajectory to {gap:.1e}"
        contestants.append((f"{name} floor", lambda name=name: _floor_step_times(
            inputs, floor_for(_timed_method(name, problem)))))
    pink_reason = known["pink"].cannot_run(problem) if "pink" in known else "the pink method is not registered"
    if any(label == "qp" for label, _ in contestants) and pink_reason is None:
        # the suite's own pink peer, with the QP IK's solver and d_s as its barrier's d_min
        qp = _timed_method("qp", problem)
        for label, setup in PINK_SETUPS.items():
            contestants.append((label, lambda setup=setup: _step_times(problem, make_method(
                "pink", problem, solver=qp.p["solver"], d_min=qp.p["d_safety"], **setup), samples)))
    times: dict[str, tuple[list[int], list[int]]] = {label: ([], []) for label, _ in contestants}
    per_round: dict[str, list[float]] = {label: [] for label, _ in contestants}
    for round_ in range(rounds + 1):
        for label, run in contestants:
            wall, cpu = run()
            if round_:  # the first pass is the warm-up
                times[label][0].extend(wall)
                times[label][1].extend(cpu)
                per_round[label].append(float(np.median(np.array(cpu) * 1e-3)))
    for label, (wall, cpu) in times.items():
        target = figures.floors if label.endswith(" floor") else figures.methods
        target[label.removesuffix(" floor")] = replace(_summary(wall, cpu), round_cpu_medians_us=per_round[label])
    for name, timed in figures.methods.items():
        if name in figures.floors:
            floor = figures.floors[name]
            figures.ratios[f"{name} / floor"] = timed.median_us / floor.median_us
            figures.ratios[f"{name} / floor (cpu)"] = timed.cpu_median_us / floor.cpu_median_us
    m, f = figures.methods, figures.floors
    for other in ("gpm", "gpm-adaptive", "gpm-improved"):
        if "stepwise" in m and other in m:
            figures.ratios[f"stepwise / {other}"] = m["stepwise"].median_us / m[other].median_us
            figures.ratios[f"stepwise / {other} (cpu)"] = m["stepwise"].cpu_median_us / m[other].cpu_median_us
        if "stepwise" in f and other in f:
            figures.ratios[f"stepwise floor / {other} floor"] = f["stepwise"].median_us / f[other].median_us
    if "qp" in m:
        for label in PINK_LABELS:
            if label in m:
                figures.ratios[f"qp / {label}"] = m["qp"].median_us / m[label].median_us
        if PINK_LABELS[0] not in m:
            figures.floor_notes["qp / pink"] = f"not measured: {pink_reason}"
    first = next((label for label, _ in contestants if not label.endswith(" floor")), None)
    if first is not None and first in known:
        trajectory = simulate(problem, make_method(first, problem))
        figures.harness_us_per_sample, figures.store_us_per_sample = _harness_and_store_cost(problem, trajectory)
    return figures


def describe(figures: SceneFigures) -> str:
    lines = [f"{figures.scene}: {figures.samples} samples, {figures.pairs} robot-obstacle pairs",
             f"  {'method':<18} {'wall us':>8} {'p90 us':>8} {'cpu us':>8} {'floor us':>9} {'floor cpu':>9} "
             f"{'/floor':>7} {'/f cpu':>7}  floor"]
    def cell(value, width: int, digits: int) -> str:  # "–" where there is no number (no floor), never "nan"
        return f"{value:{width}.{digits}f}" if value is not None and math.isfinite(value) else f"{'–':>{width}}"

    for name, timed in figures.methods.items():
        floor = figures.floors.get(name)
        wall = figures.ratios.get(f"{name} / floor")
        cpu = figures.ratios.get(f"{name} / floor (cpu)")
        lines.append(f"  {name:<18} {timed.median_us:8.1f} {timed.p90_us:8.1f} {timed.cpu_median_us:8.1f} "
                     f"{cell(floor.median_us if floor else None, 9, 1)} "
                     f"{cell(floor.cpu_median_us if floor else None, 9, 1)} "
                     f"{cell(wall, 7, 2)} {cell(cpu, 7, 2)}  {figures.floor_notes.get(name, '')}")
    for key, value in figures.ratios.items():
        if "/ floor" not in key:
            lines.append(f"  {key}: {value:.2f}")
    if "qp / pink" in figures.floor_notes:
        lines.append(f"  qp / pink: {figures.floor_notes['qp / pink']}")
    lines.append(f"  harness {figures.harness_us_per_sample:.1f} us/sample, store {figures.store_us_per_sample:.1f} "
                 f"us/sample (together {figures.harness_us_per_sample + figures.store_us_per_sample:.1f})")
    return "\n".join(lines)


PAIR_SCALING_SCENE = "panda-spheres"
PAIR_SCALING_SPHERES = (8, 32)


def with_spheres(scene_text: str, total: int) -> str:
    """The scene with extra spheres (radius 5 cm) 2-3 m away, up to ``total`` obstacles: pairs that
    every distance pass computes but that never come near the robot, so the trajectory is the same."""
    extra = []
    for i in range(total - scene_text.count("[[obstacles]]")):
        x, y = 2.0 + 0.2 * (i % 5), -0.8 + 0.2 * (i // 5)
        extra.append(f'[[obstacles]]\nname = "far-{i}"\nshape = "sphere"\ncentre = [{x:.2f}, {y:.2f}, 0.5]\n'
                     f"radius = 0.05\n")
    head, tail = scene_text.split("[path]", 1)
    return head + "\n".join(extra) + "\n[path]" + tail


def pair_scaling(methods: tuple[str, ...] = BUILT_IN, rounds: int = 10) -> dict[str, float]:
    """µs per robot–obstacle pair and step, per method: the slope of the median step time between
    the Panda scene with 8 and with 32 spheres (the added spheres far away, the trajectory alike)."""
    from redbench.problem.scene import SCENES_DIR

    text = (SCENES_DIR / f"{PAIR_SCALING_SCENE}.toml").read_text()
    with tempfile.TemporaryDirectory() as folder:
        measured = []
        for total in PAIR_SCALING_SPHERES:
            path = Path(folder) / f"{PAIR_SCALING_SCENE}-{total}.toml"
            path.write_text(with_spheres(text, total))
            measured.append(measure_scene(str(path), methods, rounds))
    small, large = measured
    return {name: (large.methods[name].median_us - small.methods[name].median_us) / (large.pairs - small.pairs)
            for name in small.methods if name in large.methods}


def run_perf(scenes: tuple[str, ...] = DEFAULT_SCENES, methods: tuple[str, ...] = BUILT_IN, rounds: int = 20,
             json_path: str | Path | None = None, scaling: bool = False) -> tuple[list[SceneFigures], dict]:
    results = [measure_scene(scene, methods, rounds) for scene in scenes]
    per_pair = pair_scaling(methods, max(3, rounds // 2)) if scaling else {}
    if json_path:
        record = {"code_version": code_version(), "timed_on": timed_on(), "rounds": rounds,
                  "floor_margin": FLOOR_MARGIN, "scenes": [asdict(r) for r in results], "us_per_pair": per_pair}
        Path(json_path).write_text(json.dumps(record, indent=2))
    return results, per_pair
