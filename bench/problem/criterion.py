"""The obstacle-avoidance index of the paper (Eq. 5) and its gradient.

``H_v = k_p (d_min − λ)²`` where ``d_min ≤ λ``, else 0 (dimensionless: ``k_p`` in 1/m²,
``d_min`` and λ in m; a scene in mm with k_p = 1 per mm² gives the paper's numbers).
``∇H_v = 2 k_p (d_min − λ) ∇d_min`` where ``d_min ≤ λ``, else 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Criterion:
    """Eq. 5 with ``k_p`` (1/m²) and threshold ``lam`` (m)."""

    k_p: float
    lam: float

    def value(self, d_min: float) -> float:
        """``H_v(d_min)`` (dimensionless)."""
        return self.k_p * (d_min - self.lam) ** 2 if d_min <= self.lam else 0.0

    def derivative(self, d_min: float) -> float:
        """``dH_v/dd_min = 2 k_p (d_min − λ)`` where ``d_min ≤ λ``, else 0 (1/m)."""
        return 2.0 * self.k_p * (d_min - self.lam) if d_min <= self.lam else 0.0

    def gradient(self, d_min: float, d_min_gradient: np.ndarray) -> np.ndarray:
        """``∇H_v = dH_v/dd_min · ∂d_min/∂q`` (per rad or per m)."""
        return self.derivative(d_min) * np.asarray(d_min_gradient)
