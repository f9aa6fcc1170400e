"""The Franka Panda's analytic inverse kinematics with q7 as the self-motion variable.

A geometric solver after He & Liu 2021 ("Analytical Inverse Kinematics for Franka Emika Panda – a
Geometrical Solver for 7-DOF Manipulators with Unconventional Design"), written from the paper's
construction for the frame ``panda_hand_tcp`` (the flange turned by −π/4 about z and moved
``d7e = 0.2104`` m along it), with the elbow case the paper leaves out (its case A1) added. Lengths (m):
``d1 = 0.333``, ``d3 = 0.316``, ``d5 = 0.384``, ``a4 = 0.0825``, ``a7 = 0.088``.

For a TCP pose ``(R, p)`` and q7:

1. flange ``p7 = p − d7e z``; joint-6 axis point ``p6 = p7 − a7 x6`` with
   ``x6 = R (cos(q7 − π/4), −sin(q7 − π/4), 0)``;
2. q4 from the triangle (shoulder p2 = (0, 0, d1), elbow p4, p6): sides ``L24 = |(a4, d3)|``,
   ``L46 = |(a4, d5)|``, ``L26 = |p6 − p2|``; its angles by ``atan2`` of Heron's form
   (``θ = atan2(√((a+b−c)(a+b+c)(c−a+b)(c+a−b)), a² + b² − c²)`` for the angle between sides a and b
   opposite c, accurate where the triangle is flat, unlike ``acos``). With ``c = atan(d5/a4) + atan(d3/a4)``:
   the elbow on one side of the line p2–p6 gives ``q4 = θ246 + c − 2π`` ∈ [−3.608, −0.467] (elbow bit 0,
   He & Liu's only case), on the other side (the mirrored elbow, elbow bit 1) ``q4 = c − θ246`` ∈
   [−0.467, 2.675]: the same triangle folded the other way. The mirrored elbow changes three signed angles:
   ``θ26H = atan(a4/d5) ∓ θ462`` (at p6, from p6→p2 to the joint-5 axis), ``θP26 = ±(3π/2 − θ246 − θ462 −
   atan(d3/a4))``-like (at p2, from p2→p6 to the joint-3 axis: ``3π/2 − θ246 − θ462 − atan(d3/a4)`` or
   ``θ246 + θ462 − π/2 − atan(d3/a4)``), and the arm plane's normal ``y3 = ±(z3 × v26)/|…|`` (the sign of
   ``sin θP26``);
3. q6, two solutions (bit ``case6``), from the angle the plane (p2, elbow, p6) makes about the joint-6 axis;
4. q1, q2 from the direction p2→P (P on the joint-5 axis at ``L_P6 = L26 sin θP26 / sin θP`` from p6, the
   signed law of sines), two solutions (bit ``case1``: q2 ≥ 0 or q2 < 0), q2 by ``atan2`` (exact near 0); q1
   is undetermined where P is straight above p2 (q2 = 0), no solution there;
5. q3 and q5 from the frames so constructed.

``branch = 4·elbow + 2·case6 + case1`` ∈ 0…7 (0…3 He & Liu's). Reach conditions hold within
``REACH_TOLERANCE`` (a triangle flat by rounding, an ``asin`` argument over 1 by rounding are clamped); a
degenerate target (p6 on the joint-6 or joint-3 axis, P at infinity) has no solution, never an exception. A
solution outside the joint limits is infeasible.
"""

from __future__ import annotations

import math

import numpy as np

from redbench.robots.planar_geometry import triangle_angle, triangle_angles

D1, D3, D5, D7E, A4, A7 = 0.333, 0.316, 0.384, 0.2104, 0.0825, 0.088
LL24, LL46 = A4**2 + D3**2, A4**2 + D5**2
L24, L46 = math.sqrt(LL24), math.sqrt(LL46)
THETA_H46 = math.atan(D5 / A4)
THETA_342 = math.atan(D3 / A4)
THETA_46H = math.atan(A4 / D5)
BRANCHES = tuple(range(8))
REACH_TOLERANCE = 1e-12  # m, and the relative slack of an asin argument: rounding (≈ 1e-15), not reach
# P within this (relative) distance of the vertical through p2: q1 undetermined, no solution
VERTICAL_EPS = 1e-12
DEGENERATE = 1e-12  # a length (m) or sine below this: the construction is undetermined, no solution
LIMIT_TOLERANCE = 1e-10  # rad: a joint this far past its limit by rounding is put on it


def _within(value: float, low: float, high: float) -> float | None:
    """``value`` clamped to [low, high] if it lies within ``LIMIT_TOLERANCE`` of it, else None."""
    if low <= value <= high:
        return value
    if low - LIMIT_TOLERANCE <= value < low:
        return low
    if high < value <= high + LIMIT_TOLERANCE:
        return high
    return None


def _unit(x: float, y: float, z: float) -> tuple[float, float, float] | None:
    n = math.sqrt(x * x + y * y + z * z)
    return None if n < DEGENERATE else (x / n, y / n, z / n)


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
    q7 = _within(q7, lower[6], upper[6])
    if q7 is None:
        return None
    elbow, rest = divmod(int(branch), 4)
    case6, case1 = divmod(rest, 2)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rotation
    z_ee = (r02, r12, r22)
    ca, sa = math.cos(q7 - math.pi / 4), -math.sin(q7 - math.pi / 4)
    x6 = _unit(r00 * ca + r01 * sa, r10 * ca + r11 * sa, r20 * ca + r21 * sa)
    if x6 is None:
        return None
    p6 = (position[0] - D7E * z_ee[0] - A7 * x6[0], position[1] - D7E * z_ee[1] - A7 * x6[1],
          position[2] - D7E * z_ee[2] - A7 * x6[2])
    v26 = (p6[0], p6[1], p6[2] - D1)
    ll26 = _dot(v26, v26)
    l26 = math.sqrt(ll26)
    tol = REACH_TOLERANCE
    if l26 < DEGENERATE or L24 + L46 + tol < l26 or L24 + l26 + tol < L46 or l26 + L46 + tol < L24:
        return None
    theta246 = triangle_angle(L24, L46, l26)
    # the angle at p6 of the triangle with sides L24, L46 about θ246 (not from l26 again: near a flat triangle a
    # second independent angle disagrees with the first by √ε)
    theta462 = math.atan2(L24 * math.sin(theta246), L46 - L24 * math.cos(theta246))
    if elbow == 0:  # He & Liu's elbow
        q4 = theta246 + THETA_H46 + THETA_342 - 2 * math.pi
        theta26h = THETA_46H + theta462
        theta_p26 = 1.5 * math.pi - theta462 - theta246 - THETA_342
    else:  # the mirrored elbow: the triangle folded the other way about p2–p6
        q4 = THETA_H46 + THETA_342 - theta246
        theta26h = THETA_46H - theta462
        theta_p26 = theta246 + theta462 - 0.5 * math.pi - THETA_342
    q4 = _within(q4, lower[3], upper[3])
    if q4 is None:
        return None
    # q6: the plane (p2, elbow, p6) seen about the joint-6 axis; R6 = [x6, y6, z6]
    d26 = -l26 * math.cos(theta26h)
    z6 = _unit(*_cross(z_ee, x6))
    y6 = _unit(*_cross(z6, x6))
    v62x, v62y = -_dot(x6, v26), -_dot(y6, v26)
    h62 = math.hypot(v62x, v62y)
    if h62 < DEGENERATE:  # p2 on the joint-6 axis: q6 undetermined
        return None
    phi6 = math.atan2(v62y, v62x)
    ratio = d26 / h62
    if abs(ratio) > 1.0 + tol:
        return None
    theta6 = math.asin(min(1.0, max(-1.0, ratio)))
    q6 = math.pi - theta6 - phi6 if case6 == 0 else theta6 - phi6
    if q6 < lower[5] - LIMIT_TOLERANCE:
        q6 += 2 * math.pi
    elif q6 > upper[5] + LIMIT_TOLERANCE:
        q6 -= 2 * math.pi
    q6 = _within(q6, lower[5], upper[5])
    if q6 is None:
        return None
    # q1, q2: the direction from p2 to P, on the joint-5 axis z5 = R6 (sin q6, cos q6, 0) at L_P6 from p6
    sin_p = math.sin(math.pi - theta_p26 - theta26h)
    if abs(sin_p) < DEGENERATE:  # the joint-3 and joint-5 axes parallel: P at infinity
        return None
    lp6 = l26 * math.sin(theta_p26) / sin_p
    s6, c6 = math.sin(q6), math.cos(q6)
    z5 = (x6[0] * s6 + y6[0] * c6, x6[1] * s6 + y6[1] * c6, x6[2] * s6 + y6[2] * c6)
    v2p = (v26[0] - lp6 * z5[0], v26[1] - lp6 * z5[1], v26[2] - lp6 * z5[2])
    l2p = math.sqrt(_dot(v2p, v2p))
    horizontal = math.hypot(v2p[0], v2p[1])
    if l2p < DEGENERATE or horizontal <= VERTICAL_EPS * l2p:
        return None
    q1 = math.atan2(v2p[1], v2p[0])
    q2 = math.atan2(horizontal, v2p[2])
    if case1 == 1:
        q1 = q1 + math.pi if q1 < 0.0 else q1 - math.pi
        q2 = -q2
    # q3: the frame of joint 3 from the arm plane; x3 in frame 2, R2 = Rz(q1) R12(q2)
    z3 = (v2p[0] / l2p, v2p[1] / l2p, v2p[2] / l2p)
    y3 = _unit(*_cross(v2p, v26))
    if y3 is None:  # p6 on the joint-3 axis: the arm plane undetermined
        return None
    if theta_p26 < 0.0:  # the mirrored elbow's plane normal
        y3 = (-y3[0], -y3[1], -y3[2])
    x3 = _cross(y3, z3)
    c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
    # columns of R2: (c1 c2, s1 c2, −s2), (−c1 s2, −s1 s2, −c2), (−s1, c1, 0)... rows of R2ᵀ:
    q3 = math.atan2(-s1 * x3[0] + c1 * x3[1], c1 * c2 * x3[0] + s1 * c2 * x3[1] - s2 * x3[2])
    # q5: the joint-5 frame from joint 6's: R5 = R6 R56ᵀ, x5 = R6 (c6, −s6, 0), y5 = R6 (0, 0, −1)
    vh4 = (D3 * z3[0] + A4 * x3[0] - p6[0] + D5 * z5[0], D3 * z3[1] + A4 * x3[1] - p6[1] + D5 * z5[1],
           D1 + D3 * z3[2] + A4 * x3[2] - p6[2] + D5 * z5[2])
    x5 = (x6[0] * c6 - y6[0] * s6, x6[1] * c6 - y6[1] * s6, x6[2] * c6 - y6[2] * s6)
    q5 = -math.atan2(-_dot(z6, vh4), _dot(x5, vh4))
    q = [_within(value, low, high) for value, low, high in zip((q1, q2, q3, q4, q5, q6, q7), lower, upper)]
    return None if None in q else np.array(q)


def _rows_unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``v`` (M × 3) made unit, and where their length is at least ``DEGENERATE``."""
    n = np.linalg.norm(v, axis=1)
    ok = n >= DEGENERATE
    return v / np.where(ok, n, 1.0)[:, None], ok


def _rows_cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross products of ``a`` and ``b`` (M × 3 or 3), written out (``numpy.cross`` costs more here)."""
    a, b = np.broadcast_arrays(a, b)
    return np.column_stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]])


def _rows_within(values: np.ndarray, low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_within` on an array: the values clamped, and where they lie within ``LIMIT_TOLERANCE``."""
    ok = (values >= low - LIMIT_TOLERANCE) & (values <= high + LIMIT_TOLERANCE)
    return np.clip(values, low, high), ok


def panda_ik_many(rotation: np.ndarray, position: np.ndarray, q7: np.ndarray, branch: int,
                  lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """:func:`panda_ik` for one TCP pose at many values of q7 (an array, M) at once, the same steps on arrays
    (module docstring): M × 7, NaN rows where the branch has no solution within the limits."""
    elbow, rest = divmod(int(branch), 4)
    case6, case1 = divmod(rest, 2)
    R = np.asarray(rotation, float)
    q7, ok = _rows_within(np.asarray(q7, float), lower[6], upper[6])
    z_ee = R[:, 2]
    angle = q7 - math.pi / 4
    x6, unit = _rows_unit(np.cos(angle)[:, None] * R[:, 0] - np.sin(angle)[:, None] * R[:, 1])
    ok &= unit
    p6 = np.asarray(position, float) - D7E * z_ee - A7 * x6
    v26 = p6 - np.array([0.0, 0.0, D1])
    l26 = np.linalg.norm(v26, axis=1)
    tol = REACH_TOLERANCE
    ok &= (l26 >= DEGENERATE) & (l26 <= L24 + L46 + tol) & (L24 + l26 + tol >= L46) & (l26 + L46 + tol >= L24)
    theta246 = triangle_angles(L24, L46, l26)
    theta462 = np.arctan2(L24 * np.sin(theta246), L46 - L24 * np.cos(theta246))
    if elbow == 0:
        q4 = theta246 + THETA_H46 + THETA_342 - 2 * math.pi
        theta26h = THETA_46H + theta462
        theta_p26 = 1.5 * math.pi - theta462 - theta246 - THETA_342
    else:
        q4 = THETA_H46 + THETA_342 - theta246
        theta26h = THETA_46H - theta462
        theta_p26 = theta246 + theta462 - 0.5 * math.pi - THETA_342
    q4, inside = _rows_within(q4, lower[3], upper[3])
    ok &= inside
    d26 = -l26 * np.cos(theta26h)
    z6, _ = _rows_unit(_rows_cross(z_ee[None, :], x6))
    y6, _ = _rows_unit(_rows_cross(z6, x6))
    v62x, v62y = -np.einsum("ij,ij->i", x6, v26), -np.einsum("ij,ij->i", y6, v26)
    h62 = np.hypot(v62x, v62y)
    ok &= h62 >= DEGENERATE
    phi6 = np.arctan2(v62y, v62x)
    ratio = d26 / np.where(ok, h62, 1.0)
    ok &= np.abs(ratio) <= 1.0 + tol
    theta6 = np.arcsin(np.clip(ratio, -1.0, 1.0))
    q6 = math.pi - theta6 - phi6 if case6 == 0 else theta6 - phi6
    q6 = np.where(q6 < lower[5] - LIMIT_TOLERANCE, q6 + 2 * math.pi,
                  np.where(q6 > upper[5] + LIMIT_TOLERANCE, q6 - 2 * math.pi, q6))
    q6, inside = _rows_within(q6, lower[5], upper[5])
    ok &= inside
    sin_p = np.sin(math.pi - theta_p26 - theta26h)
    ok &= np.abs(sin_p) >= DEGENERATE
    lp6 = l26 * np.sin(theta_p26) / np.where(ok, sin_p, 1.0)
    s6, c6 = np.sin(q6), np.cos(q6)
    z5 = x6 * s6[:, None] + y6 * c6[:, None]
    v2p = v26 - lp6[:, None] * z5
    l2p = np.linalg.norm(v2p, axis=1)
    horizontal = np.hypot(v2p[:, 0], v2p[:, 1])
    ok &= (l2p >= DEGENERATE) & (horizontal > VERTICAL_EPS * l2p)
    q1 = np.arctan2(v2p[:, 1], v2p[:, 0])
    q2 = np.arctan2(horizontal, v2p[:, 2])
    if case1 == 1:
        q1 = np.where(q1 < 0.0, q1 + math.pi, q1 - math.pi)
        q2 = -q2
    z3 = v2p / np.where(ok, l2p, 1.0)[:, None]
    y3, unit = _rows_unit(_rows_cross(v2p, v26))
    ok &= unit
    y3 = np.where((theta_p26 < 0.0)[:, None], -y3, y3)
    x3 = _rows_cross(y3, z3)
    c1, s1, c2, s2 = np.cos(q1), np.sin(q1), np.cos(q2), np.sin(q2)
    q3 = np.arctan2(-s1 * x3[:, 0] + c1 * x3[:, 1], c1 * c2 * x3[:, 0] + s1 * c2 * x3[:, 1] - s2 * x3[:, 2])
    vh4 = D3 * z3 + A4 * x3 - p6 + D5 * z5 + np.array([0.0, 0.0, D1])
    x5 = x6 * c6[:, None] - y6 * s6[:, None]
    q5 = -np.arctan2(-np.einsum("ij,ij->i", z6, vh4), np.einsum("ij,ij->i", x5, vh4))
    columns = []
    for j, values in enumerate((q1, q2, q3, q4, q5, q6, q7)):
        values, inside = _rows_within(values, lower[j], upper[j])
        ok &= inside
        columns.append(values)
    q = np.column_stack(columns)
    q[~ok] = np.nan
    return q
