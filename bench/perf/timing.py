"""``redbench perf``: per-step time of every method against its lean floor, measured in one process.

For each scene: every method (at the scene's defaults) and its floor (``floors.py``) run the
scene's path; a floor is timed only if its trajectory equals the method's to 1e-9 (the same work).
Then ``rounds`` passes, each running every method and floor once in turn (A B A B …, so drift hits
all alike), after one warm-up pass; a step's time is ``time.perf_counter_ns`` around ``step()``,
as in the harness. Reported: median and p90 per step over all timed steps, method / floor,
stepwise / classic GPM and stepwise / improved GPM, the harness's measurement cost and the store's
write cost per sample.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from redbench.method.registry import discover_methods, make_method
from redbench.perf.floors import floor_can_run, floor_for
from redbench.problem.problem import load_problem
from redbench.running.cell import CellResult, harness_series
from redbench.running.matrix import Cell
from redbench.running.metrics import compute_metrics
from redbench.running.simulate import simulate
from redbench.running.store import Store

DEFAULT_SCENES = ("paper-timing", "panda-spheres")
BUILT_IN = ("stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp")
SAME_WORK_TOLERANCE = 1e-9
PINK_LABELS = ("pink (barriers)", "pink (no barriers)")


@dataclass
class Timed:
    median_us: float
    p90_us: float
    steps: int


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


def _step_times(problem, stepper, samples) -> list[int]:
    """One run along ``samples``: ns inside each ``step`` (the harness's loop, without its checks)."""
    stepper.reset(problem, np.array(problem.q0, float))
    times = []
    for k in range(1, len(samples)):
        target = problem.sample_target(samples, k)
        dt = float(samples.times[k] - samples.times[k - 1])
        start = time.perf_counter_ns()
        stepper.step(target, float(samples.times[k]), dt)
        times.append(time.perf_counter_ns() - start)
    return times


def _floor_trajectory(problem, floor, samples) -> np.ndarray:
    floor.reset(problem, np.array(problem.q0, float))
    qs = [np.array(problem.q0, float)]
    for k in range(1, len(samples)):
        qs.append(np.array(floor.step(problem.sample_target(samples, k), float(samples.times[k]),
                                      float(samples.times[k] - samples.times[k - 1])), float))
    return np.array(qs)


def _summary(ns: list[int]) -> Timed:
    values = np.array(ns) * 1e-3
    return Timed(float(np.median(values)), float(np.percentile(values, 90)), len(values))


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
    known, _ = discover_methods()
    figures = SceneFigures(scene, len(samples), len(problem.distance_model.pair_offsets))
    contestants: list[tuple[str, callable]] = []
    for name in methods:
        if name not in known or known[name].cannot_run(problem):
            continue
        contestants.append((name, lambda name=name: make_method(name, problem)))
        floor = floor_for(make_method(name, problem))
        if floor is None or not floor_can_run(floor, problem):
            figures.floor_notes[name] = "no floor for this method or scene"
            continue
        reference = simulate(problem, make_method(name, problem)).q
        got = _floor_trajectory(problem, floor, samples)
        gap = float(np.abs(got - reference).max())
        if gap > SAME_WORK_TOLERANCE:
            figures.floor_notes[name] = f"floor differs from the method by {gap:.3g} (not timed)"
            continue
        figures.floor_notes[name] = f"same trajectory to {gap:.1e}"
        contestants.append((f"{name} floor", lambda name=name: floor_for(make_method(name, problem))))
    pink_reason = known["pink"].cannot_run(problem) if "pink" in known else "the pink method is not registered"
    if any(label == "qp" for label, _ in contestants) and pink_reason is None:
        # the suite's own pink peer, with the QP IK's solver and d_s as its barrier's d_min
        qp = make_method("qp", problem)
        for label, barriers in zip(PINK_LABELS, (True, False)):
            contestants.append((label, lambda barriers=barriers: make_method(
                "pink", problem, solver=qp.p["solver"], d_min=qp.p["d_safety"], barriers=barriers)))
    times: dict[str, list[int]] = {label: [] for label, _ in contestants}
    for round_ in range(rounds + 1):
        for label, make in contestants:
            ns = _step_times(problem, make(), samples)
            if round_:  # the first pass is the warm-up
                times[label] += ns
    for label, ns in times.items():
        target = figures.floors if label.endswith(" floor") else figures.methods
        target[label.removesuffix(" floor")] = _summary(ns)
    for name, timed in figures.methods.items():
        if name in figures.floors:
            figures.ratios[f"{name} / floor"] = timed.median_us / figures.floors[name].median_us
    m = figures.methods
    if "stepwise" in m and "gpm" in m:
        figures.ratios["stepwise / gpm"] = m["stepwise"].median_us / m["gpm"].median_us
    if "stepwise" in m and "gpm-improved" in m:
        figures.ratios["stepwise / gpm-improved"] = m["stepwise"].median_us / m["gpm-improved"].median_us
    if "qp" in m:
        for label in PINK_LABELS:
            if label in m:
                figures.ratios[f"qp / {label}"] = m["qp"].median_us / m[label].median_us
        if PINK_LABELS[0] not in m:
            figures.floor_notes["qp / pink"] = f"not measured: {pink_reason}"
    trajectory = simulate(problem, make_method(contestants[0][0], problem)) if contestants else None
    if trajectory is not None:
        figures.harness_us_per_sample, figures.store_us_per_sample = _harness_and_store_cost(problem, trajectory)
    return figures


def describe(figures: SceneFigures) -> str:
    lines = [f"{figures.scene}: {figures.samples} samples, {figures.pairs} robot-obstacle pairs",
             f"  {'method':<14} {'median us':>10} {'p90 us':>9} {'floor us':>9} {'method/floor':>13}  floor"]
    for name, timed in figures.methods.items():
        floor = figures.floors.get(name)
        ratio = f"{timed.median_us / floor.median_us:13.2f}" if floor else f"{'-':>13}"
        lines.append(f"  {name:<14} {timed.median_us:10.1f} {timed.p90_us:9.1f} "
                     f"{floor.median_us if floor else float('nan'):9.1f} {ratio}  {figures.floor_notes.get(name, '')}")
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
        Path(json_path).write_text(json.dumps({"scenes": [asdict(r) for r in results], "us_per_pair": per_pair},
                                              indent=2))
    return results, per_pair
