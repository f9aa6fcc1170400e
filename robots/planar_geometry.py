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


def triangle_angle(a: float, b: float, c: float) -> float:
    """The angle (rad) between sides a and b of a triangle with third side c (m), by ``atan2`` of Heron's form,
    ``atan2(√((a+b−c)(a+b+c)(c−a+b)(c+a−b)), a² + b² − c²)``: accurate where the triangle is flat (a stretched or
    folded elbow), where ``acos`` of the law of cosines loses √ε; sides that break the triangle inequality by
    rounding give 0 or π."""
    outer = max(0.0, (a + b - c) * (a + b + c))
    inner = max(0.0, (c - a + b) * (c + a - b))
    return math.atan2(math.sqrt(outer * inner), a * a + b * b - c * c)


def triangle_angles(a: float, b: float, c: np.ndarray) -> np.ndarray:
    """:func:`triangle_angle` for many third sides ``c`` (an array) at once."""
    outer = np.maximum(0.0, (a + b - c) * (a + b + c))
    inner = np.maximum(0.0, (c - a + b) * (c + a - b))
    return np.arctan2(np.sqrt(outer * inner), a * a + b * b - c * c)


def clipped_acos(x: float) -> float:
    """``acos`` of x clipped to [-1, 1] (guards round-off at the manifold's ends)."""
    return math.acos(min(1.0, max(-1.0, x)))
