"""The gain sweep behind the scene files' ``[methods.stepwise] k`` and ``[methods.gpm] k``: one declared rule for
both methods, on every scene whose gains are the suite's (``SWEPT_SCENES``).

Each method runs at each k of its grid (``GRIDS``); a run is *allowed* when it finishes with a max joint step
≤ ``MAX_JOINT_STEP`` (0.2 rad, or m for a prismatic joint) and a max tracking error ≤ ``ON_PATH_M`` (1 cm, the
harness's on-the-path tolerance); the pick maximises the harness's min d_min (the distance the criterion acts
on, rounded to 0.1 mm) among the allowed runs, ties to the smaller |k|. A pick at the grid's largest |k| is at
its edge (a larger gain might do better): the grid must be widened until the pick is interior. gpm-adaptive
and gpm-improved have no k (their null-space speed is ψ times the task speed), the QP and the peers no
criterion gain. The paper's scenes keep the paper's gains (``shared/paper-notes.md``): reproducing the paper is
their purpose. Given several scenes (a family's instances, ``FAMILY#i``), ``pooled_pick`` chooses the k allowed
on the most scenes, then the largest median min d_min over them.

Committed record: ``robots/scenes/gain-sweep.csv``, one row per (scene, method, k), written by
``bash scripts/gain-sweep --all``; ``tests/test_gains.py`` checks each scene file's gains against it.
"""

from __future__ import annotations

import csv
import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from redbench.problem.scene import SCENES_DIR
from redbench.running.metrics import ON_PATH_M

GRIDS = {"stepwise": (0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0),
         "gpm": (-5e-4, -5e-3, -5e-2, -0.5, -5.0, -50.0, -500.0)}
MAX_JOINT_STEP = 0.2
SWEPT_SCENES = ("panda-spheres", "panda-pose", "panda-shelf", "ur5-rail-window", "iiwa-pose", "iiwa-shelf",
                "xarm7-reach")
RECORD = SCENES_DIR / "gain-sweep.csv"


@dataclass(frozen=True)
class SweepRow:
    """One run of the sweep: the harness's min d_min (m), max tracking error (m) and max joint step (rad or m),
    NaN where it failed (``message`` then says why)."""

    scene: str
    method: str
    k: float
    min_dmin_m: float
    max_tracking_error_m: float
    max_joint_step: float
    message: str = ""


def allowed(row: SweepRow) -> bool:
    return (not row.message and row.max_joint_step <= MAX_JOINT_STEP
            and row.max_tracking_error_m <= ON_PATH_M)


def pick(rows: list[SweepRow]) -> float | None:
    """The rule's k among one scene's and method's rows (None if no run is allowed)."""
    ok = [r for r in rows if allowed(r)]
    return max(ok, key=lambda r: (round(r.min_dmin_m, 4), -abs(r.k))).k if ok else None


def at_edge(rows: list[SweepRow], k: float | None) -> bool:
    """Whether the pick is the grid's largest |k|."""
    return k is not None and abs(k) == max(abs(r.k) for r in rows)


def sweep(scene: str, method: str, grid=None) -> list[SweepRow]:
    """Run ``method`` on ``scene`` at every k of its grid through the harness."""
    from redbench.errors import RedbenchError
    from redbench.method.registry import get_method
    from redbench.problem.catalog import load_problem
    from redbench.running.cell import harness_series
    from redbench.running.metrics import compute_metrics
    from redbench.running.simulate import simulate

    problem, rows = load_problem(scene), []
    for k in GRIDS[method] if grid is None else grid:
        try:
            trajectory = simulate(problem, get_method(method)(k=k))
        except RedbenchError as exc:
            rows.append(SweepRow(scene, method, k, np.nan, np.nan, np.nan, str(exc).splitlines()[0]))
            continue
        m = compute_metrics(harness_series(problem, trajectory, trajectory.step_seconds), problem.robot.prismatic)
        rows.append(SweepRow(scene, method, k, m["min_dmin_m"], m["max_tracking_error_m"], m["max_joint_step"]))
    return rows


def pooled_pick(rows: list[SweepRow]) -> float | None:
    """Over several scenes' rows of one method: the k allowed on the most scenes, then the largest median min
    d_min over them, then the smaller |k|."""
    by_k: dict[float, list[float]] = {}
    for r in rows:
        by_k.setdefault(r.k, []).extend([r.min_dmin_m] if allowed(r) else [])
    if not any(by_k.values()):
        return None
    return max(by_k, key=lambda k: (len(by_k[k]), round(float(np.median(by_k[k])), 4) if by_k[k] else -np.inf,
                                    -abs(k)))


def write_record(rows: list[SweepRow], path: Path = RECORD) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(SweepRow.__dataclass_fields__))
        writer.writeheader()
        for r in rows:
            writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in asdict(r).items()})


def read_record(text: str) -> list[SweepRow]:
    """Rows of a record's CSV text."""
    return [SweepRow(r["scene"], r["method"], float(r["k"]), float(r["min_dmin_m"]),
                     float(r["max_tracking_error_m"]), float(r["max_joint_step"]), r["message"])
            for r in csv.DictReader(text.splitlines())]


def main(argv: list[str]) -> int:
    """``gain-sweep SCENE …`` prints every run and each pick; ``gain-sweep --all`` sweeps ``SWEPT_SCENES`` and
    writes the committed record."""
    record = argv == ["--all"]
    scenes = list(SWEPT_SCENES) if record else argv
    if not scenes:
        print("usage: gain-sweep SCENE ... | --all", file=sys.stderr)
        return 2
    everything = []
    for scene in scenes:
        for method in GRIDS:
            rows = sweep(scene, method)
            everything += rows
            for r in rows:
                print(f"{scene} {method} k={r.k:g}: " + (f"failed ({r.message})" if r.message else
                      f"min d_min {r.min_dmin_m:.4f} m, max error {r.max_tracking_error_m:.1e} m, "
                      f"max joint step {r.max_joint_step:.3f}"), flush=True)
            k = pick(rows)
            edge = " (at the grid's edge: widen the grid)" if at_edge(rows, k) else ""
            print(f"{scene} {method}: k = {k:g}{edge}" if k is not None else f"{scene} {method}: no run allowed",
                  flush=True)
    if len(scenes) > 1 and not record:
        for method in GRIDS:
            k = pooled_pick([r for r in everything if r.method == method])
            print(f"pooled {method}: k = {k}")
    if record:
        write_record(everything)
        print(f"wrote {RECORD}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
