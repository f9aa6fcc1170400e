"""Knife-edge cells: the declared perturbation probe every cell gets.

After its nominal run, every cell is run once more from ``q0 + δ`` with every obstacle moved by ``s``: δ and s
have the fixed directions of ``numpy.random.default_rng(PROBE_SEED).standard_normal(nq + 3)``, each scaled so
that its largest component is ``PERTURBATION`` (1e-9 rad, or m for a prismatic joint and for s); q0 + δ is kept
inside the joint limits, and the path is re-anchored at the perturbed task point, so it moves by about 1e-9 m
too (``Problem.perturbed``). The obstacles are moved because a family's draw places them through a finite
difference of the path (a tangent over 1e-6 of its length), which turns the last bits of a BLAS kernel into
1e-10 m of an obstacle's centre. 1e-9 is far above the rounding noise that separates two CPUs' kernels, and
far below any difference a method's quality can be judged by.

The cell is **knife-edge** when an outcome of the probe differs from the nominal run's: the status, the
number of samples in collision (so "collision free" too) or "executable as timed". The probe also
stores how far the trajectory moved, ``max_dq = max_k,j |q_probe − q_nominal|`` (rad or m); a cell whose
trajectory moved more than ``DIVERGED_DQ`` (1e-4, a hundred thousand times δ) **diverged**: it took another
way without changing an outcome this time, and on another machine it may. Measured on the families run: the
probe moved 91 % of the 11 704 trajectories by less than 1e-7, and each of the 29 cells whose outcome changed
between SkylakeX and Haswell kernels had moved by 0.02 or more (16 knife-edge, 13 diverged): a cell that is
neither is **robust**, and only robust cells are held to the committed outcomes and floats.
"""

from __future__ import annotations

import numpy as np

PERTURBATION = 1e-9  # rad (or m): the largest component of δ
PROBE_SEED = 20_261_219
DIVERGED_DQ = 1e-4  # rad (or m): a probe trajectory farther than this from the nominal one took another way
OUTCOMES = ("status", "collisions", "executable_as_timed")


def perturbation(q0: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(q0 + δ, s)`` (see the module docstring), q0 + δ clipped into ``[lower, upper]``."""
    u = np.random.default_rng(PROBE_SEED).standard_normal(len(q0) + 3)
    delta, shift = u[:-3], u[-3:]
    delta = PERTURBATION * delta / np.max(np.abs(delta))
    return np.clip(np.asarray(q0, float) + delta, lower, upper), PERTURBATION * shift / np.max(np.abs(shift))


def outcome(status: str, metrics: dict | None) -> dict:
    """The outcomes compared exactly: the status and, for an ok run, its collision count and whether it is
    executable as timed."""
    if status != "ok" or not metrics:
        return {"status": status}
    executable = metrics.get("executable_as_timed")
    return {"status": status, "collisions": int(metrics["collisions"]),
            "executable_as_timed": None if executable is None else bool(executable)}


def probe_record(nominal_status: str, nominal_metrics: dict | None, nominal_q: np.ndarray | None,
                 probe_status: str, probe_metrics: dict | None, probe_q: np.ndarray | None) -> dict:
    """What the store keeps of the probe: its status, the outcomes that flipped, ``knife_edge`` (None when the
    probe did not finish in time, so nothing is decided) and ``max_dq`` (None unless both runs are ok)."""
    if probe_status == "timeout":
        return {"perturbation": PERTURBATION, "probe_status": probe_status, "flips": [], "knife_edge": None,
                "max_dq": None}
    a, b = outcome(nominal_status, nominal_metrics), outcome(probe_status, probe_metrics)
    flips = [k for k in OUTCOMES if a.get(k) != b.get(k)]
    max_dq = None
    if nominal_q is not None and probe_q is not None and nominal_q.shape == probe_q.shape:
        max_dq = float(np.max(np.abs(probe_q - nominal_q)))
    return {"perturbation": PERTURBATION, "probe_status": probe_status, "flips": flips, "knife_edge": bool(flips),
            "max_dq": max_dq}


def probe_flags(knife_edge, max_dq) -> tuple[np.ndarray, np.ndarray]:
    """Per cell, ``(knife_edge, diverged)`` as booleans from an export's or a view's columns: ``knife_edge``
    True/False/None (or a CSV's text), ``max_dq`` a number, None or NaN; diverged only where not knife-edge."""
    knife = np.array([str(k).lower() == "true" for k in np.atleast_1d(np.asarray(knife_edge, dtype=object))])
    moved = np.array([np.nan if d is None else float(d) for d in np.atleast_1d(np.asarray(max_dq, dtype=object))])
    return knife, ~knife & (moved > DIVERGED_DQ)


def robust(knife_edge, max_dq) -> bool:
    """Neither knife-edge nor diverged (:func:`probe_flags` of one cell): the cells whose outcomes and floats are
    held to the committed ones."""
    knife, moved = probe_flags(knife_edge, max_dq)
    return not (knife[0] or moved[0])


def diverged(record: dict | None) -> bool:
    """Whether the probe's trajectory moved more than ``DIVERGED_DQ`` from the nominal one."""
    return bool(record) and record.get("max_dq") is not None and record["max_dq"] > DIVERGED_DQ
