"""The planar section of the paper's window-operation mobile manipulator (paper §4).

Joints: d2 (platform travel, m, the self-motion variable), θ3 (shoulder pitch: PE's angle
above the horizontal), θ4 (elbow pitch, clockwise, zero where EW is PE turned 45°
clockwise). See ``urdf/window_manipulator.urdf``; the coordinates are reconstructed.

Manifold, for the wrist point W and d2: ``P = P0 + (d2, 0)``, ``a = |PW|``, feasible iff
``0 < a ≤ |PE| + |EW|``; with ``β = arccos(a / (2 l))`` (``|PE| = |EW| = l``) and
``γ = atan2(W − P)``, the branch e = +1 (elbow up) is
``θ3 = γ + e β``, EW's angle ``φ = γ − e β``, ``θ4 = θ3 − π/4 − φ = 2 e β − π/4``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.robots.base import REACH_TOLERANCE_M, Interval, ManifoldPoint, Robot, segment_capsule
from redbench.robots.planar_geometry import clipped_acos, wrap_angle, wrap_angles

URDF = Path(__file__).parent / "urdf" / "window_manipulator.urdf"
ARM_LENGTH_M = 0.6
SHOULDER_AT_D2_0 = np.array([-0.8485, 1.2])
PLATFORM_LENGTH_M = 0.6
PLATFORM_HEIGHT_M = 0.4
ELBOW_OFFSET = math.pi / 4
TANGENT_EPS = 1e-9  # |sin(θ3 − φ)| below this: the arm is stretched or folded, no tangent


class WindowManifold:
    """``q = G(W, d2, e)`` for the window manipulator; see the module docstring."""

    self_motion = (0,)
    branches = (1, -1)

    def __init__(self, lower: float, upper: float, length: float = ARM_LENGTH_M):
        self.length = length
        self.d2_limits = Interval(lower, upper)

    def configuration(self, target: np.ndarray, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        d2 = float(np.atleast_1d(theta_s)[0])
        if not self.d2_limits.low <= d2 <= self.d2_limits.high:  # the platform's travel
            return ManifoldPoint(None, False)
        e = 1 if branch >= 0 else -1
        dx = float(target[0]) - (SHOULDER_AT_D2_0[0] + d2)
        dy = float(target[1]) - SHOULDER_AT_D2_0[1]
        a = math.hypot(dx, dy)
        if a < 1e-12 or a > 2 * self.length + REACH_TOLERANCE_M:
            return ManifoldPoint(None, False)
        beta = clipped_acos(a / (2 * self.length))
        gamma = math.atan2(dy, dx)
        theta3 = wrap_angle(gamma + e * beta)
        theta4 = wrap_angle(2 * e * beta - ELBOW_OFFSET)
        return ManifoldPoint(np.array([d2, theta3, theta4]), True)

    def configurations(self, target: np.ndarray, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """:meth:`configuration` at every d2 of ``thetas`` (M,) at once: M × 3, NaN rows where infeasible."""
        d2 = np.asarray(thetas, float)
        e = 1 if branch >= 0 else -1
        dx = float(target[0]) - (SHOULDER_AT_D2_0[0] + d2)
        dy = float(target[1]) - SHOULDER_AT_D2_0[1]
        a = np.hypot(dx, dy)
        feasible = (d2 >= self.d2_limits.low) & (d2 <= self.d2_limits.high)
        feasible &= (a >= 1e-12) & (a <= 2 * self.length + REACH_TOLERANCE_M)
        beta = np.arccos(np.clip(a / (2 * self.length), -1.0, 1.0))
        q = np.column_stack([d2, wrap_angles(np.arctan2(dy, dx) + e * beta), wrap_angles(2 * e * beta - ELBOW_OFFSET)])
        q[~feasible] = np.nan
        return q

    def feasible_interval(self, target: np.ndarray, near: float | None = None,
                          branch: int | None = None) -> Interval | None:
        """d2 interval where ``|PW| ≤ 2 l``: ``|W_x − P0_x − d2| ≤ sqrt((2l)² − (W_y − P0_y)²)``,
        intersected with the joint limits of d2."""
        dy = float(target[1]) - SHOULDER_AT_D2_0[1]
        reach = 2 * self.length
        if abs(dy) > reach + REACH_TOLERANCE_M:
            return None
        half = math.sqrt(max(0.0, reach**2 - dy**2))
        centre = float(target[0]) - SHOULDER_AT_D2_0[0]
        low, high = max(centre - half, self.d2_limits.low), min(centre + half, self.d2_limits.high)
        return Interval(low, high) if low <= high else None

    def segment_feasible(self, target: np.ndarray, a: float, b: float) -> bool:
        """Every d2 between two feasible ones is feasible: the feasible set (``|PW| ≤ 2l`` within the platform's
        travel) is one interval."""
        return True

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        """``T = dq/dd2`` on the manifold at q (W fixed), in closed form, or None where the arm is
        stretched or folded. With EW's angle ``φ = θ3 − π/4 − θ4`` and ``s = l sin(θ3 − φ)``:
        ``dθ3/dd2 = cos φ / s``, ``dθ4/dd2 = (cos θ3 + cos φ) / s`` (Cramer's rule on
        ``J_o dq_o = −J_s``, ``J_s = (1, 0)``)."""
        theta3 = float(q[1])
        phi = theta3 - ELBOW_OFFSET - float(q[2])
        den = self.length * math.sin(theta3 - phi)
        if abs(den) < TANGENT_EPS * self.length:
            return None
        return np.array([1.0, math.cos(phi) / den, (math.cos(theta3) + math.cos(phi)) / den])

    def branch_of(self, q: np.ndarray) -> int:
        """e = +1 (elbow above the line PW) where θ4 + π/4 ≥ 0, else −1."""
        return 1 if wrap_angle(q[2] + ELBOW_OFFSET) >= 0 else -1


def build() -> Robot:
    """Load the window manipulator: links PE, EW and the post KP as segments, the
    platform HIJK as a thin box (coal shapes attached to the joints)."""
    import coal

    model = pin.buildModelFromUrdf(str(URDF))
    geometry = pin.GeometryModel()
    x = np.array([1.0, 0.0, 0.0])
    geometry.addGeometryObject(segment_capsule("link_PE", model, "theta3", np.zeros(3), ARM_LENGTH_M * x))
    geometry.addGeometryObject(segment_capsule("link_EW", model, "theta4", np.zeros(3), ARM_LENGTH_M * x))
    geometry.addGeometryObject(
        segment_capsule("post_KP", model, "d2", np.array([0, PLATFORM_HEIGHT_M, 0]), np.array([0, 1.2, 0]))
    )
    platform = pin.GeometryObject(
        "platform_HIJK",
        model.getJointId("d2"),
        pin.SE3(np.eye(3), np.array([-PLATFORM_LENGTH_M / 2, PLATFORM_HEIGHT_M / 2, 0.0])),
        coal.Box(PLATFORM_LENGTH_M, PLATFORM_HEIGHT_M, 0.01),
    )
    geometry.addGeometryObject(platform)
    return Robot(
        name="window-manipulator",
        model=model,
        collision_model=geometry,
        task_frame="wrist",
        task_spaces=("xy",),
        self_motion_joints={"xy": ("d2",)},
        manifolds={"xy": WindowManifold(model.lowerPositionLimit[0], model.upperPositionLimit[0])},
        planar=True,
        draw_frames=("post_base", "theta3", "theta4", "wrist"),
        urdf_path=str(URDF),
        full_turn_joints=("theta3", "theta4"),  # the paper gives no joint limits
    )
