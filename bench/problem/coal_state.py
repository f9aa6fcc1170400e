"""coal's process-wide state that a distance depends on, pinned so that no cell's numbers depend on
the cells a process ran before it.

coal 3.0 (``src/narrowphase/support_functions.cpp``, coal-library/coal#894) keeps the Box support
function's inflation in a function-local ``static const``, set by the first box support query of
the process: ``1 + 1e-10`` if that query's direction has a zero component, else 1. The inflation
scales the box's negative faces, so every later box distance of the process is ~1e-10 × half-side
smaller or not according to which query came first (a UR5 link to a 0.12 m window frame: 1.2e-11 m;
the trajectories of the box scenes then differ by up to 3.5e-10 rad).

:func:`pin_box_support_inflation` makes the first box query a GJK one (box against capsule) from
the generic initial direction ``GUESS`` (no zero component), so the inflation is 1: every box is
its own size, in every process. :func:`box_support_is_exact` checks it by a distance known by hand.
"""

from __future__ import annotations

import coal
import numpy as np

GUESS = np.array([0.3, 0.5, 0.7])  # the first support direction: no zero component


def _distance(a, pose_a: coal.Transform3s, b, pose_b: coal.Transform3s,
              request: coal.DistanceRequest | None = None) -> float:
    return coal.distance(a, pose_a, b, pose_b, request or coal.DistanceRequest(), coal.DistanceResult())


def pin_box_support_inflation() -> None:
    """Run the process's first box support query from ``GUESS`` (see the module docstring); a no-op
    for the inflation if a box query ran before (then :func:`box_support_is_exact` tells)."""
    request = coal.DistanceRequest()
    request.gjk_initial_guess = coal.GJKInitialGuess.CachedGuess
    request.cached_gjk_guess = GUESS
    _distance(coal.Box(2.0, 2.0, 2.0), coal.Transform3s(), coal.Capsule(0.1, 0.5),
              coal.Transform3s(np.eye(3), np.array([3.0, 0.4, 0.2])), request)


def box_support_is_exact() -> bool:
    """True if the box support inflation of this process is 1: a point 3.5 m along −x from the centre
    of a 2 m cube is 2.5 m from its face x = −1 (a zero-length capsule along x, so GJK meets the face
    from a direction with zero components); inflated, it would be 2.5 − 1e-10 m."""
    along_x = coal.Transform3s(np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
                               np.array([-3.5, 0.2, 0.1]))
    return _distance(coal.Box(2.0, 2.0, 2.0), coal.Transform3s(), coal.Capsule(0.0, 0.0), along_x) == 2.5
