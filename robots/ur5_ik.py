"""The UR5's closed-form inverse kinematics (up to eight solutions), in its Denavit–Hartenberg frames.

DH (standard) parameters of the UR5 (m, rad): ``d = (0.089159, 0, 0, 0.10915, 0.09465, 0.0823)``,
``a = (0, −0.425, −0.39225, 0, 0, 0)``, ``α = (π/2, 0, 0, π/2, −π/2, 0)``; the joint angles are the
URDF's (ur_description), and ``T_base_link→tool0(q) = Rz(π) · T_DH(q)``.

For a flange pose ``(R, p)`` in the DH base frame (after Hawkins 2013, derived here in vector form):

1. ``p5 = p − d6 z6``; joint 2–4 axes are parallel to ``z1 = (sin θ1, −cos θ1, 0)`` and ``p5 · z1 = d4``:
   ``θ1 = ψ + asin(d4/ρ)`` or ``ψ + π − asin(d4/ρ)`` (``ρ, ψ`` the polar coordinates of p5 in x-y),
   infeasible where ``ρ < d4`` (shoulder bit s);
2. ``u = Rᵀ z1 = (sin θ5 cos θ6, −sin θ5 sin θ6, cos θ5)``: ``θ5 = ±atan2(|(u_x, u_y)|, u_z)`` (wrist bit w;
   ``acos(u_z)`` would carry √ε ≈ 1.5e-8 of noise near θ5 = 0), ``θ6 = atan2(−u_y / sin θ5, u_x / sin θ5)``; a
   wrist singularity (``|sin θ5| < WRIST_EPS``, far above the 1e-16 noise of ``|(u_x, u_y)|``) has no solution;
3. ``T14 = T01⁻¹ T06 T56⁻¹ T45⁻¹ = Rz(θ2 + θ3 + θ4) Rx(π/2)`` shifted by ``d4`` along z, whose x-y
   origin ``(a2 c2 + a3 c23, a2 s2 + a3 s23)`` is a planar 2R: ``|θ3| = π − γ`` (elbow bit e the sign), γ the
   triangle's angle at the elbow by ``triangle_angle`` (not ``acos(c3)``, which loses √ε where the elbow is
   straight or folded; the reach holds within ``REACH_TOLERANCE``),
   ``θ2 = atan2(y, x) − atan2(a3 sin θ3, a2 + a3 cos θ3)``, ``θ4 = θ234 − θ2 − θ3``.

Solution index ``4 s + 2 w + e`` ∈ 0…7; angles in [−π, π] (``math.remainder``).
"""

from __future__ import annotations

import math

import numpy as np

from redbench.robots.planar_geometry import triangle_angle, triangle_angles

D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
SOLUTIONS = tuple(range(8))
WRIST_EPS = 1e-7  # |sin θ5| below this: wrist singularity, θ6 undetermined (θ6's error ≈ 1e-16 / |sin θ5|)
REACH_TOLERANCE = 1e-12  # m: the shoulder's ρ ≥ d4 and the elbow's reach hold within this: rounding, not reach


def dh_transform(i: int, theta: float) -> np.ndarray:
    """``T_{i−1,i} = Rz(θ) Tz(d_i) Tx(a_i) Rx(α_i)`` (4×4) of joint i (0-based)."""
    c, s = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(ALPHA[i]), math.sin(ALPHA[i])
    return np.array([[c, -s * ca, s * sa, A[i] * c], [s, c * ca, -c * sa, A[i] * s], [0.0, sa, ca, D[i]],
                     [0.0, 0.0, 0.0, 1.0]])


def ur5_ik(R: np.ndarray, p: np.ndarray, solution: int) -> tuple[float, ...] | None:
    """Joint angles (6, rad, in (−π, π]) of solution ``solution`` for the flange pose ``(R, p)`` (DH
    base frame), or None where it does not exist; see the module docstring. Steps 2–3 in vectors:
    ``z4 = R (−sin θ6, −cos θ6, 0)``, ``x4 = R (c5 c6, −c5 s6, −s5)``, the frame-3 origin
    ``p3 = p5 − d5 z4 − d4 z1`` and, in frame 1 (``x1 = (cos θ1, sin θ1, 0)``, ``y1 = z``),
    ``(x, y) = ((p3 − (0, 0, d1)) · x1, p3_z − d1)`` and ``θ234 = atan2(x4_z, x4 · x1)``."""
    s_bit, rest = divmod(int(solution), 4)
    w_bit, e_bit = divmod(rest, 2)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    px, py, pz = p.tolist()
    d1, d4, d5, d6 = D[0], D[3], D[4], D[5]
    p5x, p5y, p5z = px - d6 * r02, py - d6 * r12, pz - d6 * r22
    rho = math.hypot(p5x, p5y)
    if rho < d4 - REACH_TOLERANCE or rho == 0.0:
        return None
    psi = math.atan2(p5y, p5x)
    alpha = math.asin(min(1.0, d4 / rho))
    theta1 = psi + alpha if s_bit == 0 else psi + math.pi - alpha
    c1, s1 = math.cos(theta1), math.sin(theta1)
    # u = Rᵀ z1, z1 = (s1, −c1, 0)
    ux, uy, uz = r00 * s1 - r10 * c1, r01 * s1 - r11 * c1, r02 * s1 - r12 * c1
    theta5 = math.atan2(math.hypot(ux, uy), uz)
    if w_bit == 1:
        theta5 = -theta5
    s5, c5 = math.sin(theta5), math.cos(theta5)
    if abs(s5) < WRIST_EPS:
        return None
    theta6 = math.atan2(-uy / s5, ux / s5)
    s6, c6 = math.sin(theta6), math.cos(theta6)
    z4x, z4y, z4z = -(r00 * s6 + r01 * c6), -(r10 * s6 + r11 * c6), -(r20 * s6 + r21 * c6)
    a, b, c = c5 * c6, -c5 * s6, -s5
    x4x, x4y, x4z = r00 * a + r01 * b + r02 * c, r10 * a + r11 * b + r12 * c, r20 * a + r21 * b + r22 * c
    p3x, p3y, p3z = p5x - d5 * z4x - d4 * s1, p5y - d5 * z4y + d4 * c1, p5z - d5 * z4z
    x, y = p3x * c1 + p3y * s1, p3z - d1
    r = math.hypot(x, y)
    if r > -A[1] - A[2] + REACH_TOLERANCE or r < abs(A[1] - A[2]) - REACH_TOLERANCE:
        return None
    theta3 = math.pi - triangle_angle(-A[1], -A[2], r)  # |θ3| = π − the triangle's angle at the elbow
    if e_bit == 1:
        theta3 = -theta3
    theta2 = math.atan2(y, x) - math.atan2(A[2] * math.sin(theta3), A[1] + A[2] * math.cos(theta3))
    theta234 = math.atan2(x4z, x4x * c1 + x4y * s1)
    theta4 = theta234 - theta2 - theta3
    return tuple(math.remainder(t, 2 * math.pi) for t in (theta1, theta2, theta3, theta4, theta5, theta6))


def ur5_ik_many(R: np.ndarray, positions: np.ndarray, solution: int) -> np.ndarray:
    """:func:`ur5_ik` for one rotation ``R`` and many flange positions ``positions`` (M × 3, DH base frame) at
    once, the same steps on arrays: M × 6 joint angles in [−π, π], NaN rows where the solution does not exist."""
    s_bit, rest = divmod(int(solution), 4)
    w_bit, e_bit = divmod(rest, 2)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    px, py, pz = np.asarray(positions, float).T
    d1, d4, d5, d6 = D[0], D[3], D[4], D[5]
    p5x, p5y, p5z = px - d6 * r02, py - d6 * r12, pz - d6 * r22
    rho = np.hypot(p5x, p5y)
    feasible = (rho >= d4 - REACH_TOLERANCE) & (rho > 0.0)
    psi = np.arctan2(p5y, p5x)
    alpha = np.arcsin(np.minimum(1.0, d4 / np.where(feasible, rho, 1.0)))
    theta1 = psi + alpha if s_bit == 0 else psi + math.pi - alpha
    c1, s1 = np.cos(theta1), np.sin(theta1)
    ux, uy, uz = r00 * s1 - r10 * c1, r01 * s1 - r11 * c1, r02 * s1 - r12 * c1
    theta5 = np.arctan2(np.hypot(ux, uy), uz)
    if w_bit == 1:
        theta5 = -theta5
    s5, c5 = np.sin(theta5), np.cos(theta5)
    feasible &= np.abs(s5) >= WRIST_EPS
    s5_safe = np.where(feasible, s5, 1.0)
    theta6 = np.arctan2(-uy / s5_safe, ux / s5_safe)
    s6, c6 = np.sin(theta6), np.cos(theta6)
    z4x, z4y, z4z = -(r00 * s6 + r01 * c6), -(r10 * s6 + r11 * c6), -(r20 * s6 + r21 * c6)
    a, b, c = c5 * c6, -c5 * s6, -s5
    x4x, x4y, x4z = r00 * a + r01 * b + r02 * c, r10 * a + r11 * b + r12 * c, r20 * a + r21 * b + r22 * c
    p3x, p3y, p3z = p5x - d5 * z4x - d4 * s1, p5y - d5 * z4y + d4 * c1, p5z - d5 * z4z
    x, y = p3x * c1 + p3y * s1, p3z - d1
    r = np.hypot(x, y)
    feasible &= (r <= -A[1] - A[2] + REACH_TOLERANCE) & (r >= abs(A[1] - A[2]) - REACH_TOLERANCE)
    theta3 = math.pi - triangle_angles(-A[1], -A[2], r)
    if e_bit == 1:
        theta3 = -theta3
    theta2 = np.arctan2(y, x) - np.arctan2(A[2] * np.sin(theta3), A[1] + A[2] * np.cos(theta3))
    theta234 = np.arctan2(x4z, x4x * c1 + x4y * s1)
    theta4 = theta234 - theta2 - theta3
    q = np.column_stack([theta1, theta2, theta3, theta4, theta5, theta6])
    q = q - 2 * math.pi * np.round(q / (2 * math.pi))
    q[~feasible] = np.nan
    return q
