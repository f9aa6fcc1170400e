"""The robot interface every method sees: kinematics from Pinocchio, geometry for coal.

A :class:`Robot` wraps a Pinocchio model loaded from a URDF, the robot's own collision
geometry (a ``pin.GeometryModel``), the task frame, joint limits, the self-motion variable
per task space and, where one exists, an analytic self-motion manifold.

Units: metres, radians, seconds. Task spaces:

* ``xy``: the task frame's origin, world x and y (planar robots), 2 rows;
* ``xyz``: the task frame's origin in the world, 3 rows;
* ``pose``: position and orientation, Jacobian rows ``[linear; angular]`` in the
  ``LOCAL_WORLD_ALIGNED`` convention, 6 rows.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import NamedTuple, Protocol

import numpy as np
import pinocchio as pin

from redbench.errors import UnknownNameError

TASK_SPACES = ("xy", "xyz", "pose")
# A target within this distance (m) of an analytic manifold's reach boundary counts as reachable
# (on the boundary): FK of a stretched arm lands ~1e-17 m outside it by rounding.
REACH_TOLERANCE_M = 1e-9
PRISMATIC_JOINT_MODELS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismatic")
_TASK_ROWS = {"xy": slice(0, 2), "xyz": slice(0, 3), "pose": slice(0, 6)}


class Interval(NamedTuple):
    """A closed interval ``[low, high]`` of the self-motion variable (rad or m)."""

    low: float
    high: float

    def contains(self, x: float, tol: float = 0.0) -> bool:
        return self.low - tol <= x <= self.high + tol

    def clip(self, x: float) -> float:
        return float(min(max(x, self.low), self.high))


class ManifoldPoint(NamedTuple):
    """The result of evaluating a self-motion manifold ``q = G(target, θs, branch)``.

    ``q`` is ``None`` exactly when ``feasible`` is false (never NaN).
    """

    q: np.ndarray | None
    feasible: bool


class Manifold(Protocol):
    """An analytic self-motion manifold of a robot for one task space.

    ``self_motion`` are the indices (into q) of the self-motion variable θs; the other
    joints follow from ``configuration``. ``branches`` lists the arm-configuration signs. A manifold whose θs
    is not a set of joints (the iiwa's arm angle) has ``self_motion = ()`` and defines ``dimension`` (r),
    ``coordinate(q)`` (θs of a configuration) and ``coordinate_bounds()`` (the range of θs); read them through
    :func:`self_motion_dimension`, :func:`self_motion_coordinate` and :func:`self_motion_bounds`.
    """

    self_motion: tuple[int, ...]
    branches: tuple[int, ...]

    def configuration(self, target: np.ndarray, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        """``q = G(target, θs, branch)``, or infeasible; ``near`` (a configuration) picks among
        equivalent joint angles (θ + 2πk) where the limits allow several; manifolds without may ignore it."""

    def feasible_interval(self, target: np.ndarray, near: float | None = None,
                          branch: int | None = None) -> Interval | None:
        """The feasible interval of θs for ``target`` (the one containing ``near``) on ``branch``
        (None: any branch; a manifold whose reach is the same on every branch may ignore it), or None."""

    def branch_of(self, q: np.ndarray) -> int:
        """The branch (arm-configuration sign) that configuration ``q`` lies on."""

    def segment_feasible(self, target: np.ndarray, a: float, b: float) -> bool:
        """Optional, for a 1-D manifold with a closed-form interval: whether every θs between the feasible ``a`` and
        ``b`` is feasible (no gap between them), so a step from one to the other needs no interval."""

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        """``dq/dθs`` along the manifold at q for a 1-D manifold, in closed form (None at a
        singular configuration); a manifold without one may omit it."""

    def configurations(self, target: np.ndarray, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """Optional, for a 1-D manifold: :meth:`configuration` at many values of θs at once (the best
        achievable's grid), ``thetas`` (M,) and ``near`` (M × nq, a row per value) → an M × nq array with a
        NaN row where the point is infeasible; :func:`configurations` falls back on a loop where omitted."""


def self_motion_dimension(manifold) -> int:
    """The number r of self-motion coordinates θs: ``manifold.dimension`` where θs is not a set of joints (the
    iiwa's arm angle), else the number of self-motion joints."""
    return int(getattr(manifold, "dimension", len(manifold.self_motion)))


def self_motion_coordinate(manifold, q: np.ndarray) -> np.ndarray:
    """θs of configuration q (r,): ``manifold.coordinate(q)`` where the manifold defines it, else the
    self-motion joints' values ``q[self_motion]``."""
    coordinate = getattr(manifold, "coordinate", None)
    return coordinate(q) if coordinate is not None else np.asarray(q, float)[list(manifold.self_motion)]


def self_motion_bounds(manifold, lower: np.ndarray, upper: np.ndarray) -> tuple[float, float]:
    """The range of a 1-D θs (rad or m): ``manifold.coordinate_bounds()`` where defined, else the self-motion
    joint's limits out of ``lower``/``upper``."""
    bounds = getattr(manifold, "coordinate_bounds", None)
    if bounds is not None:
        return bounds()
    s = manifold.self_motion[0]
    return float(lower[s]), float(upper[s])


def configurations(manifold, target, thetas: np.ndarray, branch: int, near: np.ndarray | None = None) -> np.ndarray:
    """``manifold.configurations`` where the manifold vectorises it, else :meth:`Manifold.configuration` at each
    value of ``thetas`` (M,) with the row of ``near`` (M × nq) beside it: M × nq, NaN rows where infeasible."""
    many = getattr(manifold, "configurations", None)
    if many is not None:
        return many(target, thetas, branch, near)
    rows = []
    for i, theta in enumerate(np.asarray(thetas, float)):
        point = manifold.configuration(target, np.array([theta]), branch, near=None if near is None else near[i])
        rows.append(point.q if point.feasible else None)
    width = next((len(q) for q in rows if q is not None), 0 if near is None else np.shape(near)[1])
    return np.array([np.full(width, np.nan) if q is None else q for q in rows], float).reshape(len(rows), width)


@dataclass
class Robot:
    """A robot as every method and the harness see it.

    Attributes:
        name: registry name.
        model: Pinocchio kinematic model (SI units).
        collision_model: the robot's own collision geometry (no obstacles).
        task_frame: name of the frame whose origin (or pose) is the task.
        task_spaces: task spaces the robot supports; the first is its default.
        self_motion_joints: per task space, the joint names of the self-motion variable.
        manifolds: per task space, an analytic manifold if there is one.
        planar: True for robots that move in the world x-y plane.
        draw_frames: frames whose origins, joined in order, draw the robot as a polyline.
        urdf_path: the URDF the model was loaded from.
        visual_source: a URDF or MJCF whose visual geometry the explorer's replay draws on this model's frames
            of the same names (``robots/visual.py``); "" for the file at ``urdf_path``.
        package_dirs: where that file's ``package://`` paths are looked for first.
    """

    name: str
    model: pin.Model
    collision_model: pin.GeometryModel
    task_frame: str
    task_spaces: tuple[str, ...]
    self_motion_joints: dict[str, tuple[str, ...]]
    manifolds: dict[str, Manifold] = field(default_factory=dict)
    planar: bool = False
    draw_frames: tuple[str, ...] = ()
    urdf_path: str = ""
    visual_source: str = ""
    package_dirs: tuple[str, ...] = ()
    limits: object = None  # JointLimits (robots/limits.py): published velocity, acceleration, jerk maxima
    origin: str = ""  # a robot plugin's distribution, version and code digest (keys its cells); "" for the suite's
    source_files: tuple[str, ...] = ()  # files it is built from beyond the suite's code (robots/source_files.py)
    continuous_joints: tuple[str, ...] = ()  # the URDF's continuous joints, read as revolute (robots/urdf_joints.py)
    # revolute joints whose ±π limits only write a full turn where the source gives none (the paper's planar robots):
    # an angle past ±π is one within them (the best achievable reads them modulo 2π)
    full_turn_joints: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.task_frame_id = self.model.getFrameId(self.task_frame)
        self.data = self.model.createData()

    def urdf_text(self) -> str:
        """The URDF the model was built from, as it was read: continuous joints made revolute within ±2π
        (:func:`~redbench.robots.urdf_joints.continuous_as_revolute`), so a peer that parses it sees the same
        joints and limits as Pinocchio."""
        from redbench.robots.urdf_joints import continuous_as_revolute

        text = Path(self.urdf_path).read_text()
        return continuous_as_revolute(text) if self.continuous_joints else text

    def private_copy(self) -> Robot:
        """A copy that shares nothing another holder could change: the Pinocchio model copied,
        the coal collision shapes cloned, the manifolds deep-copied."""
        return replace(self, model=self.model.copy(), collision_model=self.collision_model.clone(),
                       self_motion_joints=copy.deepcopy(self.self_motion_joints),
                       manifolds=copy.deepcopy(self.manifolds))

    # --- sizes and limits -------------------------------------------------------------
    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.model.names[1:])

    @property
    def prismatic(self) -> np.ndarray:
        """Per configuration coordinate, True for a prismatic joint (m), False for a revolute one (rad)."""
        kinds = []
        for joint in self.model.joints[1:]:
            kinds += [joint.shortname().startswith(PRISMATIC_JOINT_MODELS)] * joint.nq
        return np.array(kinds, dtype=bool)

    @property
    def q_lower(self) -> np.ndarray:
        """Lower joint position limits (rad or m)."""
        return np.array(self.model.lowerPositionLimit)

    @property
    def q_upper(self) -> np.ndarray:
        """Upper joint position limits (rad or m)."""
        return np.array(self.model.upperPositionLimit)

    @property
    def v_max(self) -> np.ndarray:
        """Joint velocity limits (rad/s or m/s), symmetric."""
        return np.array(self.model.velocityLimit)

    def task_dim(self, task_space: str) -> int:
        self.check_task_space(task_space)
        return {"xy": 2, "xyz": 3, "pose": 6}[task_space]

    def check_task_space(self, task_space: str) -> None:
        if task_space not in self.task_spaces:
            raise UnknownNameError(f"task space of robot {self.name!r}", task_space, self.task_spaces)

    def self_motion_indices(self, task_space: str) -> tuple[int, ...]:
        """Indices into q of the self-motion variable θs for ``task_space``."""
        self.check_task_space(task_space)
        names = self.self_motion_joints[task_space]
        return tuple(self.model.idx_qs[self.model.getJointId(n)] for n in names)

    def manifold(self, task_space: str) -> Manifold | None:
        """The analytic self-motion manifold for ``task_space``, if the robot has one."""
        return self.manifolds.get(task_space)

    def within_limits(self, q: np.ndarray, tol: float = 1e-12) -> bool:
        return bool(np.all(q >= self.q_lower - tol) and np.all(q <= self.q_upper + tol))

    # --- kinematics ---------------------------------------------------------------------
    def frame_placement(self, q: np.ndarray, data: pin.Data | None = None) -> pin.SE3:
        """World placement of the task frame at q (forward kinematics)."""
        data = data or self.data
        pin.framesForwardKinematics(self.model, data, q)
        return data.oMf[self.task_frame_id].copy()

    def task_point(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """World position (m) of the task frame's origin at q, 3 components."""
        return self.frame_placement(q, data).translation.copy()

    def task_value(self, q: np.ndarray, task_space: str, data: pin.Data | None = None):
        """The task at q: a position vector for ``xy``/``xyz``, a ``pin.SE3`` for ``pose``."""
        placement = self.frame_placement(q, data)
        if task_space == "pose":
            return placement
        return placement.translation[_TASK_ROWS[task_space]].copy()

    def task_jacobian(self, q: np.ndarray, task_space: str, data: pin.Data | None = None) -> np.ndarray:
        """Task Jacobian at q, ``LOCAL_WORLD_ALIGNED``, rows of the task space (m/rad, 1)."""
        data = data or self.data
        J = pin.computeFrameJacobian(self.model, data, q, self.task_frame_id, pin.LOCAL_WORLD_ALIGNED)
        return J[_TASK_ROWS[task_space]].copy()

    def draw_points(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """World positions (k×3, m) of ``draw_frames`` at q: the robot as a polyline."""
        data = data or self.data
        pin.framesForwardKinematics(self.model, data, q)
        return np.array([data.oMf[self.model.getFrameId(f)].translation for f in self.draw_frames])


SEARCH_STEP = 0.05  # rad or m: the stride of an interval search before bisection
SEARCH_TOL = 1e-10  # rad or m: an interval end found by bisection is this close to the true one


def search_interval(feasible, near: float, low: float, high: float, step: float = SEARCH_STEP,
                    tol: float = SEARCH_TOL) -> Interval | None:
    """The piece of ``{x ∈ [low, high] : feasible(x)}`` around ``near``, found numerically: strides of
    ``step`` outwards from ``near`` until infeasible (or a bound), then bisection to ``tol``. If
    ``near`` is infeasible, the feasible piece nearest to it on a grid of ``step`` is searched from.
    Pieces narrower than ``step`` between strides are not resolved (see the callers' docstrings)."""
    near = min(max(near, low), high)
    if not feasible(near):
        grid = np.arange(low, high + step, step).clip(low, high)
        candidates = [x for x in sorted(grid, key=lambda x: abs(x - near)) if feasible(x)]
        if not candidates:
            return None
        near = float(candidates[0])

    def end(direction: float, bound: float) -> float:
        inside = near
        while True:
            trial = inside + direction * step
            if (trial - bound) * direction >= 0.0:
                if feasible(bound):
                    return bound
                outside = bound
                break
            if not feasible(trial):
                outside = trial
                break
            inside = trial
        while abs(outside - inside) > tol:
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if feasible(mid) else (inside, mid)
        return inside

    return Interval(end(-1.0, low), end(1.0, high))


SCAN_STEP = 1e-3  # rad or m: the dense scan of scanned_pieces (the strided search took 0.05)
SUSPECT_POINTS = 64  # a suspect stride is scanned again at this many interior points
JUMP_FACTOR, JUMP_FLOOR = 4.0, 1e-3  # a stride whose joint step exceeds 4 × its neighbours' (and 1 mrad) is suspect


def _ends(feasible, inside: float, outside: float, tol: float = SEARCH_TOL) -> float:
    """Bisection from a feasible ``inside`` towards an infeasible ``outside`` to ``tol``: the last feasible value."""
    while abs(outside - inside) > tol:
        middle = 0.5 * (inside + outside)
        inside, outside = (middle, outside) if feasible(middle) else (inside, middle)
    return inside


def _suspect_strides(q: np.ndarray, ok: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Strides i → i+1 (both feasible) that may hide a gap: a joint's cubic Hermite interpolant (slopes by
    central differences of the scan) leaves its limits between them (a joint dipping past a limit and back), or
    the joint step is ``JUMP_FACTOR`` times its neighbours' (a fold of the IK: a thin reach gap, a 2π jump)."""
    step = np.remainder(np.diff(q, axis=0) + np.pi, 2 * np.pi) - np.pi  # equivalent angles: no false 2π jump
    both = ok[:-1] & ok[1:]
    size = np.max(np.abs(np.nan_to_num(step)), axis=1)
    before = np.concatenate([[np.inf], size[:-1]])
    after = np.concatenate([size[1:], [np.inf]])
    neighbour = np.minimum(np.where(np.isfinite(before), before, after), np.where(np.isfinite(after), after, before))
    jump = size > np.maximum(JUMP_FACTOR * np.where(np.isfinite(neighbour), neighbour, 0.0), JUMP_FLOOR)
    slope = np.zeros_like(q)  # per unit stride
    slope[1:-1] = 0.5 * (step[:-1] + step[1:])
    slope[0], slope[-1] = step[0], step[-1]
    slope = np.nan_to_num(slope)
    a, b, ma, mb = q[:-1], q[:-1] + step, slope[:-1], slope[1:]
    dips = np.zeros(len(step), bool)
    for t in np.linspace(0.0, 1.0, 9)[1:-1]:  # the Hermite basis at interior points of each stride
        h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
        value = h00 * a + h10 * ma + h01 * b + h11 * mb
        # a revolute joint compared modulo 2π is not needed: the scan's own values are within the limits
        dips |= np.any((value < lower) | (value > upper), axis=1)
    return np.flatnonzero(both & (jump | np.nan_to_num(dips).astype(bool)))


def scanned_pieces(configurations_many, feasible_one, branches, low: float, high: float, lower: np.ndarray,
                   upper: np.ndarray) -> list[Interval]:
    """The feasible pieces of θs over [low, high] (the union over ``branches``), by a dense scan: every
    ``SCAN_STEP`` at once (``configurations_many(thetas, branch)`` → rows, NaN where infeasible;
    ``feasible_one(theta, branch)`` the scalar test the ends are bisected with); each stride
    that may hide a gap (:func:`_suspect_strides`: a joint's Hermite interpolant past a limit, or a joint step
    far above its neighbours') scanned again at ``SUSPECT_POINTS`` interior points; every piece's ends found by
    bisection to ``SEARCH_TOL``. It resolves every piece and gap wider than the stride, and the narrower ones
    where a suspect stride shows them (to stride / 64)."""
    count = max(2, int(math.ceil((high - low) / SCAN_STEP)) + 1)
    grid = np.linspace(low, high, count)
    pieces: list[Interval] = []
    for branch in branches:
        q = configurations_many(grid, branch)
        ok = np.isfinite(q[:, 0])
        thetas, feasible = [grid], [ok]
        suspects = _suspect_strides(q, ok, lower, upper)
        if len(suspects):
            fractions = np.arange(1, SUSPECT_POINTS + 1) / (SUSPECT_POINTS + 1)
            inner = (grid[suspects][:, None] + (grid[suspects + 1] - grid[suspects])[:, None] * fractions).ravel()
            thetas.append(inner)
            feasible.append(np.isfinite(configurations_many(inner, branch)[:, 0]))
        theta = np.concatenate(thetas)
        order = np.argsort(theta, kind="stable")
        theta, flag = theta[order], np.concatenate(feasible)[order]

        def one(x: float, b=branch) -> bool:
            return bool(feasible_one(x, b))

        edges = np.flatnonzero(np.diff(flag.astype(int)))
        starts = [0] if flag[0] else []
        starts += [int(e) + 1 for e in edges if not flag[e]]
        for first in starts:
            last = first
            while last + 1 < len(flag) and flag[last + 1]:
                last += 1
            lo = float(theta[first]) if first == 0 else _ends(one, float(theta[first]), float(theta[first - 1]))
            hi = float(theta[last]) if last == len(flag) - 1 else _ends(one, float(theta[last]), float(theta[last + 1]))
            pieces.append(Interval(lo, hi))
    pieces.sort()
    merged: list[Interval] = []
    for piece in pieces:  # the union over branches
        if merged and piece.low <= merged[-1].high:
            merged[-1] = Interval(merged[-1].low, max(merged[-1].high, piece.high))
        else:
            merged.append(piece)
    return merged


def jacobian_tangent(model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray, index: int,
                     rows: slice = slice(0, 6), cond_max: float = 1e10) -> np.ndarray | None:
    """``T = dq/dθs`` along a 1-D self-motion manifold at q, θs = ``q[index]``: J's null vector scaled to
    ``T[index] = 1``, from ``J_o T_o = −J_s`` (``J`` the frame Jacobian, ``LOCAL_WORLD_ALIGNED``, task
    rows ``rows``; o the other joints). None where J_o is singular (condition number > ``cond_max``)."""
    J = pin.computeFrameJacobian(model, data, q, frame_id, pin.LOCAL_WORLD_ALIGNED)[rows]
    others = [i for i in range(model.nv) if i != index]
    J_o = J[:, others]
    if np.linalg.cond(J_o) > cond_max:
        return None
    tangent = np.ones(model.nv)
    tangent[others] = -np.linalg.solve(J_o, J[:, index])
    return tangent


class SearchedPoseManifold:
    """Base of a 1-D ``pose`` manifold with a closed-form ``configuration`` (written by the subclass)
    whose feasible set has no closed form: ``feasible_interval`` by :func:`search_interval` (over
    :func:`self_motion_bounds`: the joint's limits, or a subclass's ``coordinate_bounds``), ``branch_of``
    by solving every branch at q's own pose, ``tangent`` from the Jacobian (:func:`jacobian_tangent`).
    Subclasses set ``self_motion`` (one index) and ``branches``."""

    self_motion: tuple[int, ...]
    branches: tuple[int, ...]
    interval_by_search = True

    def __init__(self, model: pin.Model, frame_id: int):
        self.model = model
        self.frame_id = frame_id
        self.data = model.createData()
        self.lower = np.array(model.lowerPositionLimit)
        self.upper = np.array(model.upperPositionLimit)

    def configuration(self, target: pin.SE3, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        raise NotImplementedError

    def feasible_interval(self, target: pin.SE3, near: float | None = None,
                          branch: int | None = None) -> Interval | None:
        """The piece of θs around ``near`` (default: mid-range) where ``branch`` (None: any) has a solution: the
        piece containing ``near``, else the nearest, from :func:`scanned_pieces` where the subclass vectorises
        ``configurations``, else by :func:`search_interval`."""
        branches = self.branches if branch is None else (branch,)
        low, high = self_motion_bounds(self, self.lower, self.upper)
        start = 0.5 * (low + high) if near is None else near
        if getattr(self, "configurations", None) is not None:
            pieces = scanned_pieces(lambda thetas, b: self.configurations(target, thetas, b),
                                    lambda x, b: self.configuration(target, np.array([x]), b).feasible, branches,
                                    low, high, self.lower, self.upper)
            if not pieces:
                return None
            return min(pieces, key=lambda p: 0.0 if p.contains(start) else min(abs(start - p.low), abs(start - p.high)))

        def feasible(theta: float) -> bool:
            return any(self.configuration(target, np.array([theta]), b).feasible for b in branches)

        return search_interval(feasible, start, low, high)

    def branch_of(self, q: np.ndarray) -> int:
        """The branch whose solution at q's own pose and θs is nearest to q (it reproduces q to rounding
        where q is covered)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        pose = self.data.oMf[self.frame_id]
        theta = self_motion_coordinate(self, q)
        distances = []
        for b in self.branches:
            solution = self.configuration(pose, theta, b, near=q).q
            distances.append(np.inf if solution is None else float(np.max(np.abs(solution - q))))
        return self.branches[int(np.argmin(distances))]

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        """``dq/dθs`` at q: the null vector of the 6 × n task Jacobian with its θs component 1."""
        return jacobian_tangent(self.model, self.data, self.frame_id, q, self.self_motion[0])


def segment_capsule(name: str, model: pin.Model, joint: str, start: np.ndarray, end: np.ndarray,
                    radius: float = 0.0) -> pin.GeometryObject:
    """A capsule of ``radius`` (m) whose axis is the segment start→end in ``joint``'s frame.

    With radius 0 the capsule is the segment itself, so coal's distance to a point is the
    point-to-segment distance.
    """
    import coal

    start, end = np.asarray(start, float), np.asarray(end, float)
    axis = end - start
    length = float(np.linalg.norm(axis))
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / length).matrix()
    placement = pin.SE3(rotation, (start + end) / 2)
    jid = model.getJointId(joint)
    return pin.GeometryObject(name, jid, placement, coal.Capsule(radius, length))
