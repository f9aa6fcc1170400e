"""The KUKA LBR iiwa 14's closed-form inverse kinematics with the arm angle ψ as the self-motion variable.

The iiwa is an S-R-S arm (Shimizu et al. 2008, "Analytical inverse kinematic computation for 7-DOF redundant
manipulators with joint limits and its application to redundancy resolution", IEEE T-RO 24(5)): joints 1–3
meet at the shoulder S, joint 4 is the elbow E, joints 5–7 meet at the wrist W. Its kinematics in standard
Denavit–Hartenberg form ``A_i = Rz(θ_i) Tz(d_i) Rx(α_i)`` (equal, joint for joint and sign for sign, to the
URDF of ``pybullet_data/kuka_iiwa/model.urdf``; ``tests/test_iiwa.py`` checks it against Pinocchio):
``α = (−π/2, π/2, π/2, −π/2, −π/2, π/2, 0)``, ``d = (d_bs, 0, d_se, 0, d_ew, 0, d_wf)`` with
``d_bs = 0.36``, ``d_se = 0.42``, ``d_ew = 0.40`` m (KUKA's iiwa 14 R820) and ``d_wf`` the wrist–task-frame
distance (0.126 m to the flange).

**The arm angle.** For a flange pose ``(R, p)`` the wrist is ``W = p − d_wf R ẑ``; with ``L = |W − S|`` and
``u = (W − S)/L`` the elbow lies on a circle about u: ``E(ψ) = S + d_se (cos α u + sin α (cos ψ v + sin ψ
u × v))``, α the triangle's angle at S (between S→E and S→W, ``atan2`` of Heron's form, exact for a flat
triangle). ``v`` is world z made perpendicular to u, so ψ = 0 puts the elbow above the line S–W in the vertical
plane through it, the plane of θ3 = 0: Shimizu's reference plane (where W is straight above or below S, v is
world x made perpendicular instead: the reference is undefined there and the choice is arbitrary). ψ ∈ [−π, π].

**The joints for (ψ, branch).** With the upper arm ``a = (E − S)/d_se = (c1 s2, s1 s2, c2)``:
``θ2 = g_s atan2(√(a_x² + a_y²), a_z)``, ``θ1 = atan2(g_s a_y, g_s a_x)`` (shoulder sign g_s). The forearm
``f = (W − E)/d_ew`` in frame 2 is ``(−c3 s4, −s3 s4, c4)``: ``θ4 = g_e (π − β)``, β the triangle's angle at E
(elbow sign g_e), ``θ3 = atan2(−g_e f_y, −g_e f_x)``. The flange's axis in frame 4 is ``(c5 s6, s5 s6, c6)``:
``θ6 = g_w atan2(…)``, ``θ5 = atan2(g_w z_y, g_w z_x)`` (wrist sign g_w), and θ7 from ``R_6^7 = Rz(θ7)``.
``branch = 4·(g_e < 0) + 2·(g_w < 0) + (g_s < 0)`` ∈ 0…7; each branch is continuous in ψ away from the
shoulder (a vertical), elbow (θ4 = 0) and wrist (θ6 = 0) singular sets, where an angle is undetermined and the
formulas pick one (the pose is still reached). A solution with a joint past its limit (beyond ``LIMIT_TOLERANCE``
of rounding) is infeasible; a target beyond reach (``|d_se − d_ew| ≤ L ≤ d_se + d_ew``, within
``REACH_TOLERANCE``) has no solution.
"""

from __future__ import annotations

import math

import numpy as np

from redbench.robots.planar_geometry import triangle_angle

D_BS, D_SE, D_EW = 0.36, 0.42, 0.40  # m: base–shoulder, shoulder–elbow, elbow–wrist (KUKA iiwa 14 R820)
ALPHA = (-math.pi / 2, math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, math.pi / 2, 0.0)
BRANCHES = tuple(range(8))
REACH_TOLERANCE = 1e-12  # m: a triangle flat by rounding is flat, not out of reach
LIMIT_TOLERANCE = 1e-10  # rad: a joint this far past its limit by rounding is put on it
SINGULAR_EPS = 1e-9  # |sin θ2| or |sin θ6| below this: the shoulder or wrist singular set
VERTICAL_EPS = 1e-9  # |u × z| below this: W straight above or below S, world x is the reference instead
SHOULDER = np.array([0.0, 0.0, D_BS])


def branch_signs(branch: int) -> tuple[float, float, float]:
    """``(g_s, g_e, g_w)``, the shoulder, elbow and wrist signs of ``branch`` (module docstring)."""
    return (-1.0 if branch & 1 else 1.0, -1.0 if branch & 4 else 1.0, -1.0 if branch & 2 else 1.0)


def signs_branch(q2: float, q4: float, q6: float) -> int:
    """The branch whose signs are those of θ2, θ4, θ6 (0 counts as positive)."""
    return 4 * (q4 < 0) + 2 * (q6 < 0) + (q2 < 0)


def _rx(alpha: float) -> np.ndarray:
    c, s = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


RX = tuple(_rx(a) for a in ALPHA)


def _rz_many(theta: np.ndarray) -> np.ndarray:
    """M × 3 × 3 rotations about z by ``theta`` (M,)."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.zeros((len(theta), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1], out[:, 2, 2] = c, -s, s, c, 1.0
    return out


def reference(wrist: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | None:
    """``(u, v, u × v, L)`` of the module docstring for wrist centre ``wrist`` (m), or None if W is at S."""
    x = np.asarray(wrist, float) - SHOULDER
    length = float(np.linalg.norm(x))
    if length < REACH_TOLERANCE:
        return None
    u = x / length
    up = np.array([0.0, 0.0, 1.0]) if math.hypot(u[0], u[1]) > VERTICAL_EPS else np.array([1.0, 0.0, 0.0])
    v = up - (up @ u) * u
    v /= np.linalg.norm(v)
    return u, v, np.cross(u, v), length


def arm_angle(shoulder: np.ndarray, elbow: np.ndarray, wrist: np.ndarray) -> float | None:
    """ψ (rad) of the elbow position ``elbow`` about the line S–W (module docstring); None where the arm is
    stretched or folded (the elbow on the line: ψ undefined) or W is at S."""
    ref = reference(wrist)
    if ref is None:
        return None
    u, v, w, _ = ref
    e = np.asarray(elbow, float) - np.asarray(shoulder, float)
    x, y = float(e @ v), float(e @ w)
    if math.hypot(x, y) < 1e-12:
        return None
    return math.atan2(y, x)


def arm_angle_gradient(elbow: np.ndarray, wrist: np.ndarray) -> np.ndarray | None:
    """``∂ψ/∂E`` (rad/m, 3) at a fixed S and W: with ``x = (E − S)·v``, ``y = (E − S)·w``,
    ``dψ = (x w − y v)·dE / (x² + y²)``; None where ψ is undefined."""
    ref = reference(wrist)
    if ref is None:
        return None
    _, v, w, _ = ref
    e = np.asarray(elbow, float) - SHOULDER
    x, y = float(e @ v), float(e @ w)
    rho2 = x * x + y * y
    if rho2 < 1e-20:
        return None
    return (x * w - y * v) / rho2


def iiwa_ik_many(rotation: np.ndarray, position: np.ndarray, psi: np.ndarray, branch: int, d_wf: float,
                 lower: np.ndarray, upper: np.ndarray, near: np.ndarray | None = None) -> np.ndarray:
    """The configurations (M × 7, rad) of task-frame pose ``(rotation, position)`` (the frame ``d_wf`` m past
    the wrist along the last axis) at every arm angle of ``psi`` (M,) on ``branch`` (module docstring); a NaN
    row where there is no solution within the joint limits ``lower``/``upper`` (7,). On the shoulder (wrist)
    singular set, ``|sin θ2|`` (``|sin θ6|``) below ``SINGULAR_EPS``, only θ1 + θ3 (θ5 + θ7) is determined: θ1
    (θ5) is taken from ``near`` (a configuration, or M × 7 rows) where given, so a configuration there is found
    again."""
    psi = np.atleast_1d(np.asarray(psi, float))
    m = len(psi)
    out = np.full((m, 7), np.nan)
    rotation = np.asarray(rotation, float)
    wrist = np.asarray(position, float) - d_wf * rotation[:, 2]
    ref = reference(wrist)
    if ref is None:
        return out
    u, v, w, length = ref
    if length > D_SE + D_EW + REACH_TOLERANCE or length < abs(D_SE - D_EW) - REACH_TOLERANCE:
        return out
    g_s, g_e, g_w = branch_signs(branch)
    alpha = triangle_angle(D_SE, length, D_EW)  # at S, between S→E and S→W
    beta = triangle_angle(D_SE, D_EW, length)  # at E
    a = (math.cos(alpha) * u[None, :] + math.sin(alpha) * (np.cos(psi)[:, None] * v[None, :]
                                                            + np.sin(psi)[:, None] * w[None, :]))
    a /= np.linalg.norm(a, axis=1)[:, None]
    elbow = SHOULDER[None, :] + D_SE * a
    q = np.empty((m, 7))
    q[:, 1] = g_s * np.arctan2(np.hypot(a[:, 0], a[:, 1]), a[:, 2])
    q[:, 0] = np.arctan2(g_s * a[:, 1], g_s * a[:, 0])
    near = None if near is None else np.broadcast_to(np.asarray(near, float), (m, 7))
    if near is not None:
        q[:, 0] = np.where(np.hypot(a[:, 0], a[:, 1]) < SINGULAR_EPS, near[:, 0], q[:, 0])
    r02 = _rz_many(q[:, 0]) @ RX[0] @ _rz_many(q[:, 1]) @ RX[1]
    f = (wrist[None, :] - elbow) / D_EW
    f2 = np.einsum("mji,mj->mi", r02, f)  # R_0^2ᵀ f
    q[:, 3] = np.full(m, g_e * (math.pi - beta))
    q[:, 2] = np.arctan2(-g_e * f2[:, 1], -g_e * f2[:, 0])
    r04 = r02 @ _rz_many(q[:, 2]) @ RX[2] @ _rz_many(q[:, 3]) @ RX[3]
    r47 = np.einsum("mji,jk->mik", r04, rotation)  # R_0^4ᵀ R
    z = r47[:, :, 2]
    q[:, 5] = g_w * np.arctan2(np.hypot(z[:, 0], z[:, 1]), z[:, 2])
    q[:, 4] = np.arctan2(g_w * z[:, 1], g_w * z[:, 0])
    if near is not None:
        q[:, 4] = np.where(np.hypot(z[:, 0], z[:, 1]) < SINGULAR_EPS, near[:, 4], q[:, 4])
    r46 = _rz_many(q[:, 4]) @ RX[4] @ _rz_many(q[:, 5]) @ RX[5]
    r67 = np.einsum("mji,mjk->mik", r46, r47)  # R_4^6ᵀ R_4^7 = Rz(θ7)
    q[:, 6] = np.arctan2(r67[:, 1, 0], r67[:, 0, 0])
    low, high = np.asarray(lower, float) - LIMIT_TOLERANCE, np.asarray(upper, float) + LIMIT_TOLERANCE
    inside = np.all((q >= low) & (q <= high), axis=1)
    out[inside] = np.clip(q[inside], lower, upper)  # a joint past its limit by rounding is put on it
    return out


def iiwa_ik(rotation: np.ndarray, position: np.ndarray, psi: float, branch: int, d_wf: float,
            lower: np.ndarray, upper: np.ndarray, near: np.ndarray | None = None) -> np.ndarray | None:
    """:func:`iiwa_ik_many` at one arm angle: the configuration (7,), or None."""
    q = iiwa_ik_many(rotation, position, np.array([psi]), branch, d_wf, lower, upper, near)[0]
    return None if np.isnan(q[0]) else q
