"""Beyond the paper: the stepwise method on the spatial arms' analytic manifolds, checked on stored
results (the spatial matrix). Per spatial scene with both stepwise cells (analytic, the default, and
``manifold = "numeric"``):

* exact full-pose tracking: max position error ≤ 1e-9 m and max orientation error ≤ 1e-9 rad at
  every sample (harness FK);
* every link clear on this one scene (coal: min clearance > 0, no contact): one instance, so the verdict
  names the family whose collision-free rate over many instances says how often it holds (``FAMILY_OF``);
* the numeric manifold follows the same path: ``max_k ‖q_k^analytic − q_k^numeric‖_∞ ≤ 1e-8``;
* the per-step times of both, side by side (median; timing, not judged).

Each clause has its own verdict; the row's overall verdict holds only if all three do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from redbench.reporting.claims import FAILS, HOLDS, MISSING, cell_name
from redbench.reporting.results_view import ResultsView

EXACT_POSE = 1e-9  # m and rad
SAME_PATH = 1e-8  # rad or m
# the family drawn around a spatial scene: its collision-free rate (results/families) is the one to quote
FAMILY_OF = {"panda-pose": "panda-pose-clutter", "ur5-rail-window": "ur5-rail-clutter",
             "iiwa-pose": "iiwa-pose-clutter"}


@dataclass(frozen=True)
class SpatialCheck:
    scene: str
    tracking: str  # measured figures, analytic manifold
    same_path: str  # analytic vs numeric
    step_times: str  # median per-step times, side by side
    verdict: str  # all three clauses
    exact: str = MISSING  # the tracking clause's verdict
    clear: str = MISSING  # the clearance clause's, on this one scene
    same: str = MISSING  # the numeric-manifold clause's


def check_scene(view: ResultsView, scene: str) -> SpatialCheck:
    """The checks of the module docstring on one scene."""
    analytic = view.ok_cell(scene, "stepwise")
    numeric = view.ok_cell(scene, "stepwise", manifold="numeric")
    if analytic is None or numeric is None or analytic.max_orientation_error_rad is None:
        return SpatialCheck(scene, "stepwise cells (analytic and numeric, pose task) missing", "–", "–", MISSING)
    exact = analytic.max_tracking_error_m <= EXACT_POSE and analytic.max_orientation_error_rad <= EXACT_POSE
    clear = analytic.min_clearance_m > 0 and analytic.collisions == 0
    series = [view.series(analytic.key), view.series(numeric.key)]
    if any(s is None for s in series):
        named = ", ".join(cell_name(c) for c, s in zip((analytic, numeric), series) if s is None)
        return SpatialCheck(scene, f"no stored series for {named}", "–", "–", MISSING)
    difference = float(np.max(np.abs(series[0].q - series[1].q)))
    tracking = (f"max error {analytic.max_tracking_error_m:.2g} m, {analytic.max_orientation_error_rad:.2g} rad; "
                f"min clearance {analytic.min_clearance_m * 1e3:.1f} mm, {analytic.collisions:.0f} contacts")
    step_times = (f"analytic {analytic.median_step_s * 1e6:.0f} µs, numeric {numeric.median_step_s * 1e6:.0f} µs "
                  f"({numeric.median_step_s / analytic.median_step_s:.2f}×)")
    family = FAMILY_OF.get(scene)
    where = f"the rate over many: {family}, the families report" if family else "no family drawn around it"
    clear_text = f"{HOLDS if clear else FAILS} on this one scene ({where})"
    same = difference <= SAME_PATH
    return SpatialCheck(scene, tracking, f"max |Δq| {difference:.2g}", step_times,
                        HOLDS if exact and clear and same else FAILS, HOLDS if exact else FAILS, clear_text,
                        HOLDS if same else FAILS)


def spatial_checks(view: ResultsView, scenes: list[str]) -> list[SpatialCheck]:
    """:func:`check_scene` for each of ``scenes`` (the spatial scenes of a run)."""
    return [check_scene(view, scene) for scene in scenes]
