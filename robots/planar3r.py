"""The paper's planar 3R arm and its analytic self-motion manifold (paper §3.1).

Convention (paper Fig. 2): angles from +y, clockwise positive; link i points along
``(sin φi, cos φi)``, ``φi = θ1 + … + θi``. Self-motion variable θ1 (joint 1).

Manifold, for the end point W and θ1 (paper Eq. 4, e = ±1 the elbow sign):

* ``S = l1 (sin θ1, cos θ1)``, ``a = |SW|``, feasible iff ``|l2 − l3| ≤ a ≤ l2 + l3``;
* ``θ3 = e (π − arccos((l2² + l3² − a²) / (2 l2 l3)))``;
* ``θ2 = ∠(OS → SW) − e · arccos((a² + l2² − l3²) / (2 a l2))``, the first term the signed
  clockwise angle from OS to SW, wrapped to (−π, π].
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.robots.base import REACH_TOLERANCE_M, Interval, ManifoldPoint, Robot, segment_capsule
from redbench.robots.planar_geometry import wrap_angle, wrap_angles

URDF = Path(__file__).parent / "urdf" / "planar3r.urdf"
LINK_LENGTHS_M = (0.1, 0.1, 0.1)
TANGENT_EPS = 1e-9  # |sin θ3| below this: the elbow is stretched or folded, no tangent


def clockwise_angle(x: float, y: float) -> float:
    """Angle (rad) of the vector (x, y) from +y, clockwise positive: ``atan2(x, y)``."""
    return math.atan2(x, y)


class Planar3RManifold:
    """``q = G(W, θ1, e)`` for the planar 3R arm; see the module docstring."""

    self_motion = (0,)
    branches = (1, -1)

    def __init__(self, lengths: tuple[float, float, float] = LINK_LENGTHS_M):
        self.l1, self.l2, self.l3 = lengths

    def configuration(self, target: np.ndarray, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        xw, yw = float(target[0]), float(target[1])
        theta1 = theta_s.item(0) if isinstance(theta_s, np.ndarray) else float(np.atleast_1d(theta_s)[0])
        e = 1 if branch >= 0 else -1
        l1, l2, l3 = self.l1, self.l2, self.l3
        swx, swy = xw - l1 * math.sin(theta1), yw - l1 * math.cos(theta1)
        a = math.hypot(swx, swy)
        tol = REACH_TOLERANCE_M
        if a < abs(l2 - l3) - tol or a > l2 + l3 + tol or a < 1e-12:
            return ManifoldPoint(None, False)
        # The elbow angle β = π − arccos((l2² + l3² − a²)/(2 l2 l3)) and ∠WSE, written with
        # atan2 so that they stay accurate near the stretched and folded ends:
        # cos β = (a² − l2² − l3²)/(2 l2 l3), sin β = sqrt(((l2+l3)² − a²)(a² − (l2−l3)²))/(2 l2 l3),
        # ∠WSE = atan2(l3 sin β, l2 + l3 cos β).
        outer = max(0.0, (l2 + l3 - a) * (l2 + l3 + a))
        inner = max(0.0, (a - abs(l2 - l3)) * (a + abs(l2 - l3)))
        sin_beta = math.sqrt(outer * inner)
        cos_beta = a * a - l2 * l2 - l3 * l3
        beta = math.atan2(sin_beta, cos_beta)
        os_to_sw = wrap_angle(clockwise_angle(swx, swy) - theta1)
        angle_wse = math.atan2(l3 * sin_beta, 2 * l2 * l3 * l2 + l3 * cos_beta)
        theta2 = wrap_angle(os_to_sw - e * angle_wse)
        return ManifoldPoint(np.array([theta1, theta2, e * beta]), True)

    def configurations(self, target: np.ndarray, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """:meth:`configuration` at every θ1 of ``thetas`` (M,) at once, the same formulas on arrays: M × 3,
        NaN rows where ``|SW|`` is out of reach."""
        theta1 = np.asarray(thetas, float)
        e = 1 if branch >= 0 else -1
        l1, l2, l3 = self.l1, self.l2, self.l3
        swx, swy = float(target[0]) - l1 * np.sin(theta1), float(target[1]) - l1 * np.cos(theta1)
        a = np.hypot(swx, swy)
        tol = REACH_TOLERANCE_M
        feasible = (a >= abs(l2 - l3) - tol) & (a <= l2 + l3 + tol) & (a >= 1e-12)
        outer = np.maximum(0.0, (l2 + l3 - a) * (l2 + l3 + a))
        inner = np.maximum(0.0, (a - abs(l2 - l3)) * (a + abs(l2 - l3)))
        sin_beta = np.sqrt(outer * inner)
        beta = np.arctan2(sin_beta, a * a - l2 * l2 - l3 * l3)
        os_to_sw = wrap_angles(np.arctan2(swx, swy) - theta1)
        angle_wse = np.arctan2(l3 * sin_beta, 2 * l2 * l3 * l2 + l3 * (a * a - l2 * l2 - l3 * l3))
        q = np.column_stack([theta1, wrap_angles(os_to_sw - e * angle_wse), e * beta])
        q[~feasible] = np.nan
        return q

    def feasible_interval(self, target: np.ndarray, near: float | None = None,
                          branch: int | None = None) -> Interval | None:
        """θ1 interval where ``|l2 − l3| ≤ |SW| ≤ l2 + l3``.

        With ``ρ = |OW|``, ``α`` the clockwise angle of W from +y and
        ``|SW|² = ρ² + l1² − 2 l1 ρ cos(θ1 − α)``, the condition is
        ``cos(θ1 − α) ≥ c_out = (ρ² + l1² − (l2 + l3)²) / (2 l1 ρ)`` and
        ``cos(θ1 − α) ≤ c_in = (ρ² + l1² − (l2 − l3)²) / (2 l1 ρ)``. Returns the piece
        containing ``near`` (or the one nearest to it), None if nothing is feasible.
        """
        xw, yw = float(target[0]), float(target[1])
        rho = math.hypot(xw, yw)
        tol = REACH_TOLERANCE_M
        far, near_end = self.l2 + self.l3, abs(self.l2 - self.l3)
        # |SW| takes every value in [|ρ − l1|, ρ + l1]; it must meet [|l2 − l3|, l2 + l3]
        if abs(rho - self.l1) > far + tol or rho + self.l1 < near_end - tol:
            return None
        if rho < 1e-15:  # W at the base: |SW| = l1 whatever θ1
            return Interval(-math.pi, math.pi)
        alpha = clockwise_angle(xw, yw)
        c_out = (rho**2 + self.l1**2 - far**2) / (2 * self.l1 * rho)
        c_in = (rho**2 + self.l1**2 - near_end**2) / (2 * self.l1 * rho)
        c_out, c_in = min(c_out, 1.0), max(c_in, -1.0)  # on the boundary within tol
        outer = math.pi if c_out <= -1 else math.acos(c_out)
        inner = 0.0 if c_in >= 1 else math.acos(c_in)
        pieces = [Interval(alpha + inner, alpha + outer), Interval(alpha - outer, alpha - inner)]
        if inner == 0.0:
            pieces = [Interval(alpha - outer, alpha + outer)]
        if near is None:
            return pieces[0]
        # compare in the unwrapped frame of ``near``
        def shifted(p: Interval) -> Interval:
            centre = (p.low + p.high) / 2
            shift = near - wrap_angle(near - centre) - centre
            return Interval(p.low + shift, p.high + shift)

        pieces = [shifted(p) for p in pieces]
        return min(pieces, key=lambda p: 0.0 if p.contains(near) else min(abs(near - p.low), abs(near - p.high)))

    def segment_feasible(self, target: np.ndarray, a: float, b: float) -> bool:
        """Whether θ1 can move from the feasible ``a`` to the feasible ``b`` inside one piece of
        :meth:`feasible_interval` (no gap between them), without computing it: ``|SW|² = ρ² + l1² − 2 l1 ρ
        cos(θ1 − α)`` is largest at ``θ1 = α + π`` and smallest at ``θ1 = α`` (mod 2π), so the segment stays in
        one piece iff it holds no ``α + π + 2πk`` (where a piece ends, at the reach limit or, if the whole circle
        is reachable, at the interval's cut) and, if it holds an ``α + 2πk``, ``|ρ − l1| ≥ |l2 − l3|`` there
        (within the reach tolerance)."""
        xw, yw = float(target[0]), float(target[1])
        rho = math.hypot(xw, yw)
        if rho < 1e-15:  # W at the base: one piece, [−π, π]
            return -math.pi <= min(a, b) and max(a, b) <= math.pi
        low, high = min(a, b), max(a, b)
        alpha = clockwise_angle(xw, yw)

        def holds(angle: float) -> bool:  # some angle + 2πk in [low, high]
            return math.ceil((low - angle) / (2 * math.pi)) <= math.floor((high - angle) / (2 * math.pi))

        if holds(alpha + math.pi):
            return False
        return not (holds(alpha) and abs(rho - self.l1) < abs(self.l2 - self.l3) - REACH_TOLERANCE_M)

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        """``T = dq/dθ1`` on the manifold at q (W fixed), in closed form, or None where the elbow is
        stretched or folded (sin θ3 = 0). With ``φi = θ1 + … + θi``, ``J_o dq_o = −J_s`` solved by
        Cramer's rule on the link directions:
        ``dθ2/dθ1 = −1 − l1 sin(φ1 − φ3) / (l2 sin(φ2 − φ3))``,
        ``dθ3/dθ1 = −l1 (l2 sin(φ2 − φ1) + l3 sin(φ3 − φ1)) / (l2 l3 sin(φ2 − φ3))``."""
        p1 = float(q[0])
        p2 = p1 + float(q[1])
        p3 = p2 + float(q[2])
        den = math.sin(p2 - p3)
        if abs(den) < TANGENT_EPS:
            return None
        d2 = -1.0 - self.l1 * math.sin(p1 - p3) / (self.l2 * den)
        d3 = -self.l1 * (self.l2 * math.sin(p2 - p1) + self.l3 * math.sin(p3 - p1)) / (self.l2 * self.l3 * den)
        return np.array([1.0, d2, d3])

    def branch_of(self, q: np.ndarray) -> int:
        """e = +1 (left elbow) where θ3 ≥ 0, else −1."""
        return 1 if q[2] >= 0 else -1


def build() -> Robot:
    """Load the planar 3R from its URDF; links as radius-0 capsules (segments)."""
    model = pin.buildModelFromUrdf(str(URDF))
    geometry = pin.GeometryModel()
    y = np.array([0.0, 1.0, 0.0])
    for i, (joint, length) in enumerate(zip(("theta1", "theta2", "theta3"), LINK_LENGTHS_M), start=1):
        geometry.addGeometryObject(segment_capsule(f"link{i}", model, joint, np.zeros(3), length * y))
    return Robot(
        name="planar3r",
        model=model,
        collision_model=geometry,
        task_frame="tip",
        task_spaces=("xy",),
        self_motion_joints={"xy": ("theta1",)},
        manifolds={"xy": Planar3RManifold()},
        planar=True,
        draw_frames=("theta1", "theta2", "theta3", "tip"),
        urdf_path=str(URDF),
        full_turn_joints=("theta1", "theta2", "theta3"),  # the paper gives no joint limits
    )
