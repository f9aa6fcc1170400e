"""The main job's guide (called by scripts/main): each phase announced with what it computes and an estimate,
and a closing summary of what was produced and where.

The estimate is the phase's measured time in the last committed run of the main job
(``results/main-times.json``, read from git HEAD, with the CPU it ran on): a figure measured on this kind of
machine, not a promise.

Usage: ``main-phases.py start PHASE`` · ``main-phases.py end PHASE`` · ``main-phases.py summary``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TIMES = ROOT / "results" / "main-times.json"
CLOCK = ROOT / "results" / ".main-clock.json"  # this run's phase start and end times (not committed)
PHASES = {
    "setup": ("set up .venv with the pinned versions of constraints.txt", None, 1),
    "paper": ("the paper's claims: its four scenes x the four methods and the QP IK, timed (claim 6 with perf)",
              "paper", 1),
    "peers": ("the built-ins beside pink, Drake DiffIK (with and without collisions), Drake IK and mink", "peers", 1),
    "spatial": ("the spatial arms (Panda, UR5 on a rail, iiwa, xArm 7 and Jaco2 named inline) x every method and "
                "peer", "spatial", 1),
    "families": ("seeded instances of six scene families: rates with intervals, paired tests, Holm", "families", 2),
    "confirmatory": ("200 fresh instances of each spatial family, declared before the run: verdicts beside the "
                     "families'", "confirmatory", 2),
}


def _git_show(path: str) -> str | None:
    out = subprocess.run(["git", "show", f"HEAD:{path}"], cwd=ROOT, capture_output=True, text=True)
    return out.stdout if out.returncode == 0 else None


def estimate_s(phase: str) -> tuple[float | None, str]:
    """Seconds the phase is expected to take, and where the figure comes from."""
    recorded = _git_show("results/main-times.json")
    if recorded:
        times = json.loads(recorded)
        if phase in times.get("phases", {}):
            return times["phases"][phase], f"measured in the last committed run on {times.get('cpu', 'this machine')}"
    return None, "no committed run of the main job to go by yet"


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.0f} min" if seconds >= 90 else f"{seconds:.0f} s"


def start(phase: str) -> None:
    clock = json.loads(CLOCK.read_text()) if CLOCK.is_file() and phase != "setup" else {}
    clock[phase] = {"start": time.time()}
    CLOCK.parent.mkdir(parents=True, exist_ok=True)
    CLOCK.write_text(json.dumps(clock))
    seconds, source = estimate_s(phase)
    number = list(PHASES).index(phase) + 1
    guess = f"about {_minutes(seconds)} ({source})" if seconds is not None else source
    print(f"\n=== [{number}/{len(PHASES)}] {phase}: {PHASES[phase][0]}\n    expected: {guess}", flush=True)


def end(phase: str) -> None:
    clock = json.loads(CLOCK.read_text())
    clock[phase]["end"] = time.time()
    CLOCK.write_text(json.dumps(clock))
    print(f"=== {phase} done in {_minutes(clock[phase]['end'] - clock[phase]['start'])}", flush=True)


def _cpu() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return "unknown CPU"


def summary() -> None:
    """Per matrix: cells by status, the report and explorer; the phase times, written to results/main-times.json
    (committed with the results: the next run's estimates)."""
    import pandas as pd

    clock = json.loads(CLOCK.read_text())
    phases = {p: round(c["end"] - c["start"], 1) for p, c in clock.items() if "end" in c}
    import os

    TIMES.write_text(json.dumps({"cpu": _cpu(), "cpus": os.cpu_count(), "phases": phases,
                                 "total_s": round(sum(phases.values()), 1)}, indent=2) + "\n")
    print(f"\n=== the main job took {_minutes(sum(phases.values()))}: "
          + ", ".join(f"{p} {_minutes(s)}" for p, s in phases.items()))
    for _, matrix, _ in PHASES.values():
        if not matrix or not (ROOT / "results" / matrix / "cells.csv").is_file():
            continue
        cells = pd.read_csv(ROOT / "results" / matrix / "cells.csv", usecols=["status"])
        counts = ", ".join(f"{n} {s}" for s, n in cells.status.value_counts().items())
        explorer = ROOT / "results" / matrix / "explore" / "index.html"
        print(f"  {matrix:<13} {len(cells):>6} cells ({counts}); read results/{matrix}/report.md"
              + (f", browse results/{matrix}/explore/index.html" if explorer.is_file() else ""))
    print("  start with results/paper/report.md (the paper's claims, each with its verdict), then "
          "results/families/report.md (rates and paired tests over seeded instances)")


if __name__ == "__main__":
    {"start": start, "end": end, "summary": lambda *_: summary()}[sys.argv[1]](*sys.argv[2:])
