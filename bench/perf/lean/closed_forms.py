"""The self-motion manifolds ``q = G(target, θs, branch)`` written out on Python floats for the floors.

Every solver returns a list of joint values or None (infeasible); ``near`` is the previous
configuration where equivalent angles (θ + 2πk) must be chosen.

* planar 3R (paper Eq. 4, angles from +y, clockwise): ``S = l1 (sin θ1, cos θ1)``, ``a = |SW|``,
  elbow β from ``cos β = (a² − l2² − l3²)/(2 l2 l3)``, ``θ3 = e β``, ``θ2 = ∠(OS→SW) − e ∠WSE``,
  ``∠WSE = atan2(l3 sin β, l2 + l3 cos β)``; the feasible θ1 set from
  ``|SW|² = ρ² + l1² − 2 l1 ρ cos(θ1 − α)``; the tangent by Cramer's rule.
* Panda, pose task, θs = q7 (He & Liu 2021, §III.B, the elbow case their paper solves): the flange
  and joint-6 point from q7, q4 from the shoulder–elbow–wrist triangle, q6 (bit ``case6``), q1 and q2
  from the shoulder direction (bit ``case1``), q3 and q5 from the frames; lengths (m) ``d1 = 0.333,
  d3 = 0.316, d5 = 0.384, a4 = 0.0825, a7 = 0.088`` and the TCP ``0.2104`` beyond the flange.
* UR5 on a rail, θs = rail x: the target in the arm's DH base frame, then Hawkins' closed form
  (shoulder, wrist and elbow bits, 8 branches).
* numeric (any arm): Levenberg–Marquardt on the non-redundant joints with θs locked,
  ``Δq_o = (J_oᵀ J_o + μ I)⁻¹ J_oᵀ e``, μ ÷10 on success and ×10 on failure, to ``|e| ≤ 1e-12``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

REACH_TOL = 1e-9  # m: a target this close outside an arm's reach counts as on its boundary
TWO_PI = 2.0 * math.pi


def wrap(x: float) -> float:
    """x wrapped into (−π, π]."""
    y = math.remainder(x, TWO_PI)
    return math.pi if y == -math.pi else y


class Planar3R:
    """The paper's planar 3R; link lengths read from the model's joint and tip placements."""

    branches = (1, -1)

    def __init__(self, model: pin.Model, frame: int):
        self.l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
        self.l2 = float(np.linalg.norm(model.jointPlacements[3].translation))
        self.l3 = float(np.linalg.norm(model.frames[frame].placement.translation))

    def solve(self, target, theta1: float, e: int, near=None) -> list | None:
        l1, l2, l3 = self.l1, self.l2, self.l3
        wx, wy = float(target[0]) - l1 * math.sin(theta1), float(target[1]) - l1 * math.cos(theta1)
        a = math.hypot(wx, wy)
        if a < abs(l2 - l3) - REACH_TOL or a > l2 + l3 + REACH_TOL or a < 1e-12:
            return None
        scale = 2.0 * l2 * l3
        sin_b = math.sqrt(max(0.0, (l2 + l3 - a) * (l2 + l3 + a)) * max(0.0, (a - abs(l2 - l3)) * (a + abs(l2 - l3))))
        cos_b = a * a - l2 * l2 - l3 * l3
        beta = math.atan2(sin_b, cos_b)
        wse = math.atan2(l3 * sin_b, scale * l2 + l3 * cos_b)
        return [theta1, wrap(wrap(math.atan2(wx, wy) - theta1) - e * wse), e * beta]

    def interval(self, target, near: float) -> tuple[float, float] | None:
        """The piece of feasible θ1 containing (or nearest to) ``near``, unwrapped around it."""
        l1, far, close = self.l1, self.l2 + self.l3, abs(self.l2 - self.l3)
        rho = math.hypot(float(target[0]), float(target[1]))
        if abs(rho - l1) > far + REACH_TOL or rho + l1 < close - REACH_TOL:
            return None
        if rho < 1e-15:
            return -math.pi, math.pi
        alpha = math.atan2(float(target[0]), float(target[1]))
        c_out = min((rho * rho + l1 * l1 - far * far) / (2 * l1 * rho), 1.0)
        c_in = max((rho * rho + l1 * l1 - close * close) / (2 * l1 * rho), -1.0)
        outer = math.pi if c_out <= -1 else math.acos(c_out)
        inner = 0.0 if c_in >= 1 else math.acos(c_in)
        pieces = [(alpha - outer, alpha + outer)] if inner == 0.0 else [(alpha + inner, alpha + outer),
                                                                         (alpha - outer, alpha - inner)]
        best, best_gap = None, math.inf
        for low, high in pieces:
            centre = 0.5 * (low + high)
            shift = near - wrap(near - centre) - centre
            low, high = low + shift, high + shift
            gap = 0.0 if low <= near <= high else min(abs(near - low), abs(near - high))
            if gap < best_gap:
                best, best_gap = (low, high), gap
        return best

    def segment_feasible(self, target, a: float, b: float) -> bool:
        """θ1 stays in one piece of the interval from a to b: the segment holds no ``α + π`` (mod 2π), where
        ``|SW|²`` peaks and a piece ends, and, if it holds an ``α`` (where ``|SW|²`` dips), ``|ρ − l1| ≥ |l2 − l3|``."""
        rho = math.hypot(float(target[0]), float(target[1]))
        low, high = min(a, b), max(a, b)
        if rho < 1e-15:
            return -math.pi <= low and high <= math.pi
        alpha = math.atan2(float(target[0]), float(target[1]))
        if math.ceil((low - alpha - math.pi) / TWO_PI) <= math.floor((high - alpha - math.pi) / TWO_PI):
            return False
        hole = abs(rho - self.l1) < abs(self.l2 - self.l3) - REACH_TOL
        return not (hole and math.ceil((low - alpha) / TWO_PI) <= math.floor((high - alpha) / TWO_PI))

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        p1 = float(q[0])
        p2 = p1 + float(q[1])
        p3 = p2 + float(q[2])
        den = math.sin(p2 - p3)
        if abs(den) < 1e-9:
            return None
        l1, l2, l3 = self.l1, self.l2, self.l3
        return np.array([1.0, -1.0 - l1 * math.sin(p1 - p3) / (l2 * den),
                         -l1 * (l2 * math.sin(p2 - p1) + l3 * math.sin(p3 - p1)) / (l2 * l3 * den)])

    def branch_of(self, q: np.ndarray) -> int:
        """e = +1 where θ3 ≥ 0, else −1."""
        return 1 if q[2] >= 0 else -1


D1, D3, D5, D7E, A4, A7 = 0.333, 0.316, 0.384, 0.2104, 0.0825, 0.088


class PandaPose:
    """He & Liu's geometric IK for ``panda_hand_tcp`` with q7 free; branch ``2·case6 + case1``."""

    branches = (0, 1, 2, 3)

    def __init__(self, lower: np.ndarray, upper: np.ndarray):
        self.lower, self.upper = lower.tolist(), upper.tolist()
        self.ll24, self.ll46 = A4 * A4 + D3 * D3, A4 * A4 + D5 * D5
        self.l24, self.l46 = math.sqrt(self.ll24), math.sqrt(self.ll46)
        self.h46, self.t342, self.t46h = math.atan(D5 / A4), math.atan(D3 / A4), math.atan(A4 / D5)

    def solve(self, target, q7: float, branch: int, near=None) -> list | None:
        lo, hi = self.lower, self.upper
        if not lo[6] <= q7 <= hi[6]:
            return None
        case6, case1 = divmod(branch, 2)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = target[0].tolist()
        px, py, pz = target[1].tolist()
        c, s = math.cos(q7 - math.pi / 4), -math.sin(q7 - math.pi / 4)
        x6x, x6y, x6z = r00 * c + r01 * s, r10 * c + r11 * s, r20 * c + r21 * s
        n = math.sqrt(x6x * x6x + x6y * x6y + x6z * x6z)
        x6x, x6y, x6z = x6x / n, x6y / n, x6z / n
        p6x, p6y, p6z = px - D7E * r02 - A7 * x6x, py - D7E * r12 - A7 * x6y, pz - D7E * r22 - A7 * x6z
        vx, vy, vz = p6x, p6y, p6z - D1  # shoulder → joint-6 point
        ll26 = vx * vx + vy * vy + vz * vz
        l26 = math.sqrt(ll26)
        l24, l46, ll24, ll46 = self.l24, self.l46, self.ll24, self.ll46
        if l24 + l46 < l26 or l24 + l26 < l46 or l26 + l46 < l24:
            return None
        t246 = math.acos(min(1.0, max(-1.0, (ll24 + ll46 - ll26) / (2 * l24 * l46))))
        q4 = t246 + self.h46 + self.t342 - TWO_PI
        if not lo[3] <= q4 <= hi[3]:
            return None
        t462 = math.acos(min(1.0, max(-1.0, (ll26 + ll46 - ll24) / (2 * l26 * l46))))
        t26h = self.t46h + t462
        d26 = -l26 * math.cos(t26h)
        # z6 = z_ee × x6, y6 = z6 × x6 (unit)
        z6x, z6y, z6z = r12 * x6z - r22 * x6y, r22 * x6x - r02 * x6z, r02 * x6y - r12 * x6x
        n = math.sqrt(z6x * z6x + z6y * z6y + z6z * z6z)
        z6x, z6y, z6z = z6x / n, z6y / n, z6z / n
        y6x, y6y, y6z = z6y * x6z - z6z * x6y, z6z * x6x - z6x * x6z, z6x * x6y - z6y * x6x
        n = math.sqrt(y6x * y6x + y6y * y6y + y6z * y6z)
        y6x, y6y, y6z = y6x / n, y6y / n, y6z / n
        ux, uy = -(x6x * vx + x6y * vy + x6z * vz), -(y6x * vx + y6y * vy + y6z * vz)
        ratio = d26 / math.hypot(ux, uy)
        if abs(ratio) > 1.0:
            return None
        t6 = math.asin(ratio)
        phi6 = math.atan2(uy, ux)
        q6 = math.pi - t6 - phi6 if case6 == 0 else t6 - phi6
        if q6 < lo[5]:
            q6 += TWO_PI
        elif q6 > hi[5]:
            q6 -= TWO_PI
        if not lo[5] <= q6 <= hi[5]:
            return None
        tp26 = 1.5 * math.pi - t462 - t246 - self.t342
        lp6 = l26 * math.sin(tp26) / math.sin(math.pi - tp26 - t26h)
        s6, c6 = math.sin(q6), math.cos(q6)
        z5x, z5y, z5z = x6x * s6 + y6x * c6, x6y * s6 + y6y * c6, x6z * s6 + y6z * c6
        wx, wy, wz = vx - lp6 * z5x, vy - lp6 * z5y, vz - lp6 * z5z  # shoulder → P on the joint-5 axis
        l2p = math.sqrt(wx * wx + wy * wy + wz * wz)
        if math.hypot(wx, wy) <= 1e-12 * l2p:
            return None
        q1 = math.atan2(wy, wx)
        q2 = math.acos(min(1.0, max(-1.0, wz / l2p)))
        if case1 == 1:
            q1 = q1 + math.pi if q1 < 0.0 else q1 - math.pi
            q2 = -q2
        z3x, z3y, z3z = wx / l2p, wy / l2p, wz / l2p
        y3x, y3y, y3z = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx
        n = math.sqrt(y3x * y3x + y3y * y3y + y3z * y3z)
        y3x, y3y, y3z = y3x / n, y3y / n, y3z / n
        x3x, x3y, x3z = y3y * z3z - y3z * z3y, y3z * z3x - y3x * z3z, y3x * z3y - y3y * z3x
        c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
        q3 = math.atan2(-s1 * x3x + c1 * x3y, c1 * c2 * x3x + s1 * c2 * x3y - s2 * x3z)
        hx = D3 * z3x + A4 * x3x - p6x + D5 * z5x
        hy = D3 * z3y + A4 * x3y - p6y + D5 * z5y
        hz = D1 + D3 * z3z + A4 * x3z - p6z + D5 * z5z
        x5x, x5y, x5z = x6x * c6 - y6x * s6, x6y * c6 - y6y * s6, x6z * c6 - y6z * s6
        q5 = -math.atan2(-(z6x * hx + z6y * hy + z6z * hz), x5x * hx + x5y * hy + x5z * hz)
        q = [q1, q2, q3, q4, q5, q6, q7]
        for value, low, high in zip(q, lo, hi):
            if not low <= value <= high:
                return None
        return q


DH_D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
DH_A2, DH_A3 = -0.425, -0.39225


class UR5Rail:
    """The rail at x, the UR5 by Hawkins' closed form in its DH base frame (``Rz(π)`` from base_link);
    branch ``4 s + 2 w + e``."""

    branches = tuple(range(8))

    def __init__(self, model: pin.Model, lower: np.ndarray, upper: np.ndarray):
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        base = data.oMf[model.getFrameId("base_link")]
        self.to_dh = np.diag([-1.0, -1.0, 1.0]) @ base.rotation.T
        self.origin = base.translation.copy()
        self.lower, self.upper = lower.tolist(), upper.tolist()

    def solve(self, target, rail: float, branch: int, near=None) -> list | None:
        lo, hi = self.lower, self.upper
        if not lo[0] <= rail <= hi[0]:
            return None
        rotation, position = target
        R = self.to_dh @ rotation
        p = self.to_dh @ (position - self.origin - np.array([rail, 0.0, 0.0]))
        s_bit, rest = divmod(branch, 4)
        w_bit, e_bit = divmod(rest, 2)
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
        d1, d4, d5, d6 = DH_D[0], DH_D[3], DH_D[4], DH_D[5]
        px, py, pz = p.tolist()
        p5x, p5y, p5z = px - d6 * r02, py - d6 * r12, pz - d6 * r22
        rho = math.hypot(p5x, p5y)
        if rho < d4:
            return None
        alpha = math.asin(d4 / rho)
        t1 = math.atan2(p5y, p5x) + (alpha if s_bit == 0 else math.pi - alpha)
        c1, s1 = math.cos(t1), math.sin(t1)
        t5 = math.acos(min(1.0, max(-1.0, r02 * s1 - r12 * c1)))
        if w_bit == 1:
            t5 = -t5
        s5, c5 = math.sin(t5), math.cos(t5)
        if abs(s5) < 1e-9:
            return None
        t6 = math.atan2(-(r01 * s1 - r11 * c1) / s5, (r00 * s1 - r10 * c1) / s5)
        s6, c6 = math.sin(t6), math.cos(t6)
        z4x, z4y, z4z = -(r00 * s6 + r01 * c6), -(r10 * s6 + r11 * c6), -(r20 * s6 + r21 * c6)
        a, b, c = c5 * c6, -c5 * s6, -s5
        x4x, x4y, x4z = r00 * a + r01 * b + r02 * c, r10 * a + r11 * b + r12 * c, r20 * a + r21 * b + r22 * c
        p3x, p3y, p3z = p5x - d5 * z4x - d4 * s1, p5y - d5 * z4y + d4 * c1, p5z - d5 * z4z
        x, y = p3x * c1 + p3y * s1, p3z - d1
        c3 = (x * x + y * y - DH_A2 * DH_A2 - DH_A3 * DH_A3) / (2 * DH_A2 * DH_A3)
        if abs(c3) > 1.0:
            return None
        t3 = math.acos(c3) if e_bit == 0 else -math.acos(c3)
        t2 = math.atan2(y, x) - math.atan2(DH_A3 * math.sin(t3), DH_A2 + DH_A3 * math.cos(t3))
        t4 = math.atan2(x4z, x4x * c1 + x4y * s1) - t2 - t3
        q = [rail]
        for j, angle in enumerate((t1, t2, t3, t4, t5, t6), start=1):
            angle = math.remainder(angle, TWO_PI)
            if near is not None:
                angle += TWO_PI * round((float(near[j]) - angle) / TWO_PI)
            if angle < lo[j]:
                angle += TWO_PI
            elif angle > hi[j]:
                angle -= TWO_PI
            if not lo[j] <= angle <= hi[j]:
                return None
            q.append(angle)
        return q


def pose_of(model: pin.Model, data: pin.Data, frame: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(R, p)`` of ``frame`` at q."""
    pin.framesForwardKinematics(model, data, q)
    placement = data.oMf[frame]
    return placement.rotation.copy(), placement.translation.copy()


def branch_by_solving(manifold, q: np.ndarray, target, s: int) -> int:
    """The branch whose solution at q's own target and θs is nearest to q."""
    best, best_gap = manifold.branches[0], math.inf
    for b in manifold.branches:
        solution = manifold.solve(target, float(q[s]), b, near=q)
        gap = math.inf if solution is None else float(np.max(np.abs(np.array(solution) - q)))
        if gap < best_gap:
            best, best_gap = b, gap
    return best


def jacobian_null_vector(J: np.ndarray, s: int) -> np.ndarray | None:
    """J's null vector with component s equal to 1: ``J_o T_o = −J_s``; None where cond(J_o) > 1e10."""
    others = [i for i in range(J.shape[1]) if i != s]
    J_o = J[:, others]
    if np.linalg.cond(J_o) > 1e10:
        return None
    tangent = np.ones(J.shape[1])
    tangent[others] = -np.linalg.solve(J_o, J[:, s])
    return tangent


class NumericLM:
    """``q = G(target, θs)`` by Levenberg–Marquardt on the non-redundant joints, seeded with ``seed``."""

    def __init__(self, arm, self_motion: tuple[int, ...], tol: float = 1e-12, max_iterations: int = 100):
        self.arm, self.s = arm, list(self_motion)
        self.o = [i for i in range(arm.model.nq) if i not in self_motion]
        self.tol, self.max_iterations = tol, max_iterations
        self.eye = np.eye(len(self.o))

    def solve(self, target, theta_s: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        arm, o = self.arm, self.o
        q = np.array(seed, dtype=float)
        q[self.s] = theta_s
        if np.any(q < arm.q_lower) or np.any(q > arm.q_upper):
            return None
        mu = 1e-6
        err = arm.error(target, q)
        for _ in range(self.max_iterations):
            norm = np.linalg.norm(err)
            if norm <= self.tol:
                return q if np.all(q >= arm.q_lower) and np.all(q <= arm.q_upper) else None
            J = arm.jacobian(q)[:, o]
            trial = q.copy()
            trial[o] += np.linalg.solve(J.T @ J + mu * self.eye, J.T @ err)
            trial_err = arm.error(target, trial)
            if np.linalg.norm(trial_err) < norm:
                q, err, mu = trial, trial_err, max(mu * 0.1, 1e-15)
            else:
                mu *= 10.0
                if mu > 1e6:
                    break
        return None
