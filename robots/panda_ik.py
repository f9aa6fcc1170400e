"""The Franka Panda's analytic inverse kinematics with q7 as the self-motion variable.

A geometric solver after He & Liu 2021 ("Analytical Inverse Kinematics for Franka Emika Panda – a
Geometrical Solver for 7-DOF Manipulators with Unconventional Design"), written from the paper's
construction for the frame ``panda_hand_tcp`` (the flange turned by −π/4 about z and moved
``d7e = 0.2104`` m along it). Lengths (m): ``d1 = 0.333``, ``d3 = 0.316``, ``d5 = 0.384``,
``a4 = 0.0825``, ``a7 = 0.088``.

For a TCP pose ``(R, p)`` and q7:

1. flange ``p7 = p − d7e z``; joint-6 axis point ``p6 = p7 − a7 x6`` with
   ``x6 = R (cos(q7 − π/4), −sin(q7 − π/4), 0)``;
2. q4 from the triangle (shoulder p2 = (0, 0, d1), elbow, p6): sides ``L24 = |(a4, d3)|``,
   ``L46 = |(a4, d5)|``, ``L26 = |p6 − p2|``; ``θ246 = arccos((L24² + L46² − L26²) / (2 L24 L46))``,
   ``q4 = θ246 + atan(d5/a4) + atan(d3/a4) − 2π``: one solution, covering q4 ∈ [−3.608, −0.467]
   (a stretched arm with q4 ∈ (−0.467, −0.0698], which the joint limits allow, is not covered);
3. q6, two solutions (branch bit ``case6``), from the angle the plane (p2, elbow, p6) makes about the
   joint-6 axis;
4. q1, q2 from the direction p2→P (P on the joint-5 axis at ``L_P6`` from p6), two solutions (branch bit
   ``case1``: q2 ≥ 0 or q2 < 0); q1 is undetermined where P is straight above p2 (q2 = 0), and ill
   conditioned within |q2| < 0.045 rad, where the paper falls back on the current q1;
5. q3 and q5 from the frames so constructed.

``branch = 2·case6 + case1`` ∈ {0, 1, 2, 3}. A solution outside the joint limits is infeasible.
"""

from __future__ import annotations

import math

import numpy as np

D1, D3, D5, D7E, A4, A7 = 0.333, 0.316, 0.384, 0.2104, 0.0825, 0.088
LL24, LL46 = A4**2 + D3**2, A4**2 + D5**2
L24, L46 = math.sqrt(LL24), math.sqrt(LL46)
THETA_H46 = math.atan(D5 / A4)
THETA_342 = math.atan(D3 / A4)
THETA_46H = math.atan(A4 / D5)
BRANCHES = (0, 1, 2, 3)
# P within this (relative) distance of the vertical through p2: q1 undetermined, no solution
VERTICAL_EPS = 1e-12


def _unit(x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    return x / n, y / n, z / n


def _cross(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    return a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]


def _dot(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def panda_ik(rotation: np.ndarray, position: np.ndarray, q7: float, branch: int,
             lower: np.ndarray, upper: np.ndarray) -> np.ndarray | None:
    """``q`` (7, rad) with TCP pose ``(rotation, position)`` and joint 7 at ``q7`` on ``branch``, or None
    where that branch has no solution within ``[lower, upper]``; see the module docstring. (Written on
    Python floats: a 7-DOF solve is a few dozen scalar operations, cheaper than numpy's per-call cost.)"""
    return solve(rotation.tolist(), position.tolist(), q7, branch, lower.tolist(), upper.tolist())


def solve(rotation: list, position: list, q7: float, branch: int, lower: list, upper: list) -> np.ndarray | None:
    """:func:`panda_ik` on nested lists (rows of the rotation, the position, the limits)."""
    if not lower[6] <= q7 <= upper[6]:
        return None
    case6, case1 = divmod(int(branch), 2)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation
    z_ee = (r02, r12, r22)
    ca, sa = math.cos(q7 - math.pi / 4), -math.sin(q7 - math.pi / 4)
    x6 = _unit(r00 * ca + r01 * sa, r10 * ca + r11 * sa, r20 * ca + r21 * sa)
    p6 = (position[0] - D7E * z_ee[0] - A7 * x6[0], position[1] - D7E * z_ee[1] - A7 * x6[1],
          position[2] - D7E * z_ee[2] - A7 * x6[2])
    v26 = (p6[0], p6[1], p6[2] - D1)
    ll26 = _dot(v26, v26)
    l26 = math.sqrt(ll26)
    if L24 + L46 < l26 or L24 + l26 < L46 or l26 + L46 < L24:
        return None
    theta246 = math.acos(min(1.0, max(-1.0, (LL24 + LL46 - ll26) / (2 * L24 * L46))))
    q4 = theta246 + THETA_H46 + THETA_342 - 2 * math.pi
    if not lower[3] <= q4 <= upper[3]:
        return None
    # q6: the plane (p2, elbow, p6) seen about the joint-6 axis; R6 = [x6, y6, z6]
    theta462 = math.acos(min(1.0, max(-1.0, (ll26 + LL46 - LL24) / (2 * l26 * L46))))
    theta26h = THETA_46H + theta462
    d26 = -l26 * math.cos(theta26h)
    z6 = _unit(*_cross(z_ee, x6))
    y6 = _unit(*_cross(z6, x6))
    v62x, v62y = -_dot(x6, v26), -_dot(y6, v26)
    phi6 = math.atan2(v62y, v62x)
    ratio = d26 / math.hypot(v62x, v62y)
    if abs(ratio) > 1.0:
        return None
    theta6 = math.asin(ratio)
    q6 = math.pi - theta6 - phi6 if case6 == 0 else theta6 - phi6
    if q6 < lower[5]:
        q6 += 2 * math.pi
    elif q6 > upper[5]:
        q6 -= 2 * math.pi
    if not lower[5] <= q6 <= upper[5]:
        return None
    # q1, q2: the direction from p2 to P, on the joint-5 axis z5 = R6 (sin q6, cos q6, 0) at L_P6 from p6
    theta_p26 = 1.5 * math.pi - theta462 - theta246 - THETA_342
    theta_p = math.pi - theta_p26 - theta26h
    lp6 = l26 * math.sin(theta_p26) / math.sin(theta_p)
    s6, c6 = math.sin(q6), math.cos(q6)
    z5 = (x6[0] * s6 + y6[0] * c6, x6[1] * s6 + y6[1] * c6, x6[2] * s6 + y6[2] * c6)
    v2p = (v26[0] - lp6 * z5[0], v26[1] - lp6 * z5[1], v26[2] - lp6 * z5[2])
    l2p = math.sqrt(_dot(v2p, v2p))
    if math.hypot(v2p[0], v2p[1]) <= VERTICAL_EPS * l2p:
        return None
    q1 = math.atan2(v2p[1], v2p[0])
    q2 = math.acos(min(1.0, max(-1.0, v2p[2] / l2p)))
    if case1 == 1:
        q1 = q1 + math.pi if q1 < 0.0 else q1 - math.pi
        q2 = -q2
    # q3: the frame of joint 3 from the arm plane; x3 in frame 2, R2 = Rz(q1) R12(q2)
    z3 = (v2p[0] / l2p, v2p[1] / l2p, v2p[2] / l2p)
    y3 = _unit(*_cross(v2p, v26))
    x3 = _cross(y3, z3)
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    # columns of R2: (c1 c2, s1 c2, −s2), (−c1 s2, −s1 s2, −c2), (−s1, c1, 0)... rows of R2ᵀ:
    q3 = math.atan2(-s1 * x3[0] + c1 * x3[1], c1 * c2 * x3[0] + s1 * c2 * x3[1] - s2 * x3[2])
    # q5: the joint-5 frame from joint 6's: R5 = R6 R56ᵀ, x5 = R6 (c6, −s6, 0), y5 = R6 (0, 0, −1)
    vh4 = (D3 * z3[0] + A4 * x3[0] - p6[0] + D5 * z5[0], D3 * z3[1] + A4 * x3[1] - p6[1] + D5 * z5[1],
           D1 + D3 * z3[2] + A4 * x3[2] - p6[2] + D5 * z5[2])
    x5 = (x6[0] * c6 - y6[0] * s6, x6[1] * c6 - y6[1] * s6, x6[2] * c6 - y6[2] * s6)
    q5 = -math.atan2(-_dot(z6, vh4), _dot(x5, vh4))
    q = (q1, q2, q3, q4, q5, q6, q7)
    for value, low, high in zip(q, lower, upper):
        if not low <= value <= high:
            return None
    return np.array(q)
