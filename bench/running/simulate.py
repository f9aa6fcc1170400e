"""Run one method along a problem's path: the harness loop.

The method gets the path samples at its own sampling period (or the scene's); the harness
records the configuration after every step and the time spent inside ``step`` only
(``time.perf_counter_ns``). It measures nothing else on the method's behalf.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from redbench.errors import MethodFailure
from redbench.method.interface import Method
from redbench.problem.path import PathSamples


@dataclass
class Trajectory:
    """What a run produced: samples (times in s, target points in m), q at every sample
    (q[0] = q0), and the wall time of each ``step`` call (s; 0 for the first sample)."""

    samples: PathSamples
    q: np.ndarray
    step_seconds: np.ndarray


def checked_configuration(q, nq: int, k: int, t: float) -> np.ndarray:
    """``q`` as a float vector of shape ``(nq,)`` with finite entries, else :class:`MethodFailure`
    naming the step: a method's bad output fails its cell at that step, never reaches the store."""
    try:
        q = np.array(q, dtype=float, copy=True)
    except (TypeError, ValueError) as exc:
        raise MethodFailure(f"step {k} (t = {t:.6g} s) returned no configuration: {exc}") from None
    if q.shape != (nq,):
        raise MethodFailure(f"step {k} (t = {t:.6g} s) returned shape {q.shape}, expected ({nq},)")
    if not np.all(np.isfinite(q)):
        raise MethodFailure(f"step {k} (t = {t:.6g} s) returned a non-finite configuration {q.tolist()}")
    return q


def simulate(problem, method: Method) -> Trajectory:
    """Reset ``method`` at q0 and step it through every sample after the first; a step whose
    output is not a finite configuration of the robot's shape raises :class:`MethodFailure`."""
    samples = problem.samples_at(method.period)
    q = np.array(problem.q0, dtype=float)
    nq = len(q)
    method.reset(problem, q.copy())
    qs = [q.copy()]
    times = [0.0]
    for k in range(1, len(samples)):
        target = problem.sample_target(samples, k)
        dt = float(samples.times[k] - samples.times[k - 1])
        start = time.perf_counter_ns()
        q = method.step(target, float(samples.times[k]), dt)
        times.append((time.perf_counter_ns() - start) * 1e-9)
        qs.append(checked_configuration(q, nq, k, float(samples.times[k])))
    return Trajectory(samples, np.array(qs), np.array(times))
