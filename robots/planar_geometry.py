"""Small planar helpers shared by the planar robots' manifolds (angles in rad)."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle: float) -> float:
    """Wrap an angle (rad) into (-π, π], as the paper's §3.1 does for θ2."""
    wrapped = math.remainder(angle, 2 * math.pi)  # in [-π, π]
    return math.pi if wrapped == -math.pi else wrapped


def wrap_angles(angles: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` on an array, into (−π, π]: ``x − 2π round(x / 2π)`` (``math.remainder`` up to rounding)."""
    wrapped = angles - 2 * math.pi * np.round(angles / (2 * math.pi))
    return np.where(wrapped <= -math.pi, wrapped + 2 * math.pi, wrapped)


def clipped_acos(x: float) -> float:
    """``acos`` of x clipped to [-1, 1] (guards round-off at the manifold's ends)."""
    return math.acos(min(1.0, max(-1.0, x)))
