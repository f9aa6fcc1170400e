"""A :class:`Problem`: what a method is handed, loaded from a scene file and checked.

``problem_from_spec(scene)`` (``catalog.load_problem(name_or_path)`` reads the scene first) loads the
robot, builds the obstacles into a Pinocchio ``GeometryModel`` with robot–obstacle pairs, the path from the
task point at q0, the criterion, and checks that the problem can run: q0 within the joint limits, the path
within reach (for robots with an analytic manifold, through its feasibility), and no
obstacle overlapping the robot at q0.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from redbench.errors import InfeasibleProblemError, SceneFileError, UnknownNameError
from redbench.problem.criterion import Criterion
from redbench.problem.distances import DistanceEvaluator, DistanceModel
from redbench.problem.obstacles import build_scene_geometry
from redbench.problem.path import Path, PathSamples, Turn, chain
from redbench.problem.scene import SceneSpec
from redbench.robots import Robot, load_robot
from redbench.robots.base import self_motion_coordinate, self_motion_dimension
from redbench.robots.inline import RobotSourceError, inline_robot

REACH_CHECK_SAMPLES = 400
ZERO_RADIUS_M = 1e-9  # an arc this tight is a point: its per-metre figures would be rounding noise


@dataclass
class Problem:
    """Everything a method and the harness need for one scene (SI units).

    ``samples`` are the scene's own path samples; ``samples_at(period)`` resamples at a
    method's sampling period. ``distances()`` gives a private distance evaluator.
    """

    scene: SceneSpec
    robot: Robot
    task_space: str
    q0: np.ndarray
    path: Path
    samples: PathSamples
    criterion: Criterion
    distance_model: DistanceModel
    start_orientation: np.ndarray
    limits: object = None  # JointLimits: the robot's published limits, tightened by the scene's [limits]

    @property
    def name(self) -> str:
        return self.scene.name

    @property
    def geometry_model(self) -> pin.GeometryModel:
        return self.distance_model.geometry

    def distances(self) -> DistanceEvaluator:
        """A new distance evaluator with its own Pinocchio and coal data."""
        return self.distance_model.new_evaluator()

    def samples_at(self, period: float | None) -> PathSamples:
        """Path samples at ``period`` (s), or the scene's own samples for None."""
        return self.samples if period is None else self.path.resampled(period)

    def target(self, point: np.ndarray, rotation: np.ndarray | None = None):
        """The task target for a path point (m): its task-space coordinates, or for the
        ``pose`` task a ``pin.SE3`` with the path's ``rotation`` at that point (3×3; None: q0's
        orientation, the path's start)."""
        if self.task_space == "xy":
            return np.asarray(point[:2], float)
        if self.task_space == "xyz":
            return np.asarray(point, float)
        return pin.SE3(self.start_orientation if rotation is None else np.asarray(rotation, float),
                       np.asarray(point, float))

    def sample_target(self, samples: PathSamples, k: int):
        """The task target of sample k: ``target(points[k], rotations[k])``."""
        rotation = None if samples.rotations is None else samples.rotations[k]
        return self.target(samples.points[k], rotation)

    def method_defaults(self, method: str) -> dict:
        return dict(self.scene.method_defaults.get(method, {}))

    def perturbed(self, q0: np.ndarray, obstacle_shift: np.ndarray) -> Problem:
        """The same scene started from another ``q0`` (rad or m), the path re-anchored at its task point and
        orientation, and every obstacle translated by ``obstacle_shift`` (m, 3 vector). Unchecked: for a probe
        at a distance of rounding noise from the scene itself (``running.robustness``), not for a new scene."""
        q0 = np.asarray(q0, dtype=float).copy()
        placement = self.robot.frame_placement(q0)
        path = _build_path(self.scene, placement.translation.copy(), placement.rotation.copy())
        geometry = self.distance_model.geometry.clone()
        for g in geometry.geometryObjects:
            if g.name.startswith("obstacle:"):
                moved = g.placement.copy()
                moved.translation = moved.translation + np.asarray(obstacle_shift, float)
                g.placement = moved
        return replace(self, q0=q0, path=path, samples=path.samples(), start_orientation=placement.rotation.copy(),
                       distance_model=replace(self.distance_model, geometry=geometry))

    def private_copy(self) -> Problem:
        """A copy sharing nothing mutable with this one (robot model and geometry, coal shapes,
        arrays, scene): what the harness hands a method, keeping the original to measure with."""
        robot = self.robot.private_copy()
        dm = self.distance_model
        distance_model = replace(dm, model=robot.model, geometry=dm.geometry.clone(),
                                 pair_offsets=dm.pair_offsets.copy(), criterion_mask=dm.criterion_mask.copy())
        return replace(self, scene=copy.deepcopy(self.scene), robot=robot, q0=self.q0.copy(),
                       path=copy.deepcopy(self.path), samples=copy.deepcopy(self.samples),
                       criterion=replace(self.criterion), distance_model=distance_model,
                       start_orientation=self.start_orientation.copy())


def _build_path(scene: SceneSpec, start: np.ndarray, start_rotation: np.ndarray) -> Path:
    """The scene's segments from the task point at q0; pose tasks carry the orientation from q0's."""
    segments = chain(start, scene.segments)
    for i, segment in enumerate(segments):
        if getattr(segment, "radius", 1.0) <= ZERO_RADIUS_M:
            raise SceneFileError(scene.path, f"path.segments[{i}].centre",
                                 f"the arc's radius is {segment.radius:.3g} m: its centre is (next to) its start point "
                                 f"{_fmt(segment.start, scene.scale)} {scene.unit}, on the arc's axis")
    if scene.task_space != "pose":
        return Path(segments, scene.duration, scene.parts)
    turns = tuple(Turn(seg.turn_axis, seg.turn) for seg in scene.segments)
    return Path(segments, scene.duration, scene.parts, start_rotation.copy(), turns)


def _fmt(values: np.ndarray, scale: float) -> str:
    return "(" + ", ".join(f"{v / scale:.6g}" for v in values) + ")"


def problem_from_spec(scene: SceneSpec) -> Problem:
    """The checked :class:`Problem` of a validated scene (see the module docstring for the checks)."""
    try:
        robot = load_robot(scene.robot) if scene.robot_source is None else inline_robot(scene.robot_source)
    except UnknownNameError as exc:
        raise SceneFileError(scene.path, "robot", str(exc)) from None
    except RobotSourceError as exc:
        raise SceneFileError(scene.path, f"robot.{exc.key}", exc.problem) from None
    if scene.task_space not in robot.task_spaces:
        raise SceneFileError(scene.path, "task_space",
                             f"robot {robot.name!r} supports {', '.join(robot.task_spaces)}, not {scene.task_space!r}")
    if len(scene.q0) != robot.nq:
        raise SceneFileError(scene.path, "q0", f"robot {robot.name!r} has {robot.nq} joints, q0 has {len(scene.q0)}")
    q0 = scene.q0
    for i, name in enumerate(robot.joint_names):
        if not robot.q_lower[i] <= q0[i] <= robot.q_upper[i]:
            raise InfeasibleProblemError(
                f"{scene.path}: q0[{i}] ({name}) = {q0[i]:.6g} is outside the joint limits "
                f"[{robot.q_lower[i]:.6g}, {robot.q_upper[i]:.6g}]")

    placement = robot.frame_placement(q0)
    path = _build_path(scene, placement.translation.copy(), placement.rotation.copy())
    _check_reach(scene, robot, path)

    geometry, pairs = build_scene_geometry(robot.collision_model, scene.obstacles, robot.planar)
    links = scene.criterion.links
    robot_geoms = [g.name for g in robot.collision_model.geometryObjects]
    if links is not None:
        for link in links:
            if link not in robot_geoms:
                raise SceneFileError(scene.path, "criterion.links",
                                     f"unknown robot geometry {link!r}; known: {', '.join(robot_geoms)}")
    mask = np.array([scene.obstacles[o].criterion and (links is None or robot_geoms[g] in links) for g, o in pairs])
    if not mask.any():
        raise SceneFileError(scene.path, "obstacles", "no obstacle enters the criterion (criterion = true)")
    distance_model = DistanceModel(
        model=robot.model, geometry=geometry, pair_obstacle=tuple(o for _, o in pairs),
        pair_offsets=np.array([scene.obstacles[o].centre_offset for _, o in pairs]),
        criterion_mask=mask, dmin_mode=scene.criterion.dmin,
        obstacle_names=tuple(o.name for o in scene.obstacles),
    )
    problem = Problem(scene=scene, robot=robot, task_space=scene.task_space, q0=q0, path=path,
                      samples=path.samples(), criterion=Criterion(scene.criterion.k_p, scene.criterion.lam),
                      distance_model=distance_model, start_orientation=placement.rotation.copy(),
                      limits=scene_limits(scene, robot))
    report = problem.distances().report(q0)
    for pair in report.pairs:
        if pair.distance <= 0.0 and scene.obstacles[scene_index(scene, pair.obstacle)].shape != "point":
            raise InfeasibleProblemError(
                f"{scene.path}: obstacle {pair.obstacle!r} overlaps robot geometry {pair.robot_geometry!r} at q0 "
                f"(signed distance {pair.distance / scene.scale:.6g} {scene.unit})")
    return problem


def scene_limits(scene: SceneSpec, robot: Robot):
    """The robot's joint limits tightened by the scene's ``[limits]``: one value per joint, never above the
    robot's own (a scene may tighten a limit, not loosen it)."""
    from redbench.robots.limits import JointLimits, tightened

    limits = robot.limits if robot.limits is not None else JointLimits(robot.name)
    for kind, values in scene.limits.items():
        if len(values) != robot.nq:
            raise SceneFileError(scene.path, f"limits.{kind}", f"robot {robot.name!r} has {robot.nq} joints, "
                                                               f"{len(values)} limits given")
        mine = limits.of(kind)
        if mine is not None and np.any(values > mine):
            j = int(np.argmax(values > mine))
            raise SceneFileError(scene.path, f"limits.{kind}", f"joint {j} ({robot.joint_names[j]}): {values[j]:.6g} "
                                                               f"is above the robot's {mine[j]:.6g}; a scene may only "
                                                               "tighten the robot's limits")
    return tightened(limits, scene.limits) if scene.limits else limits


def scene_index(scene: SceneSpec, obstacle: str) -> int:
    return [o.name for o in scene.obstacles].index(obstacle)


def _check_reach(scene: SceneSpec, robot: Robot, path: Path) -> None:
    """Every point of the path (sampled finely) must be reachable: for a robot with an
    analytic manifold, its θs interval must be non-empty. Robots without one (the Panda)
    are not checked here: a method that cannot reach a sample fails that cell."""
    manifold = robot.manifold(scene.task_space)
    if manifold is None:
        return
    fine = path.samples(max(REACH_CHECK_SAMPLES, scene.parts))
    hint = (float(self_motion_coordinate(manifold, np.asarray(scene.q0, float))[0])
            if self_motion_dimension(manifold) == 1 else None)
    for k, (t, point) in enumerate(zip(fine.times, fine.points)):
        if scene.task_space == "pose":
            target = pin.SE3(fine.rotations[k], point)
        else:
            target = point[:2] if scene.task_space == "xy" else point
        if hint is not None and any(manifold.configuration(target, np.array([hint]), b).feasible
                                    for b in manifold.branches):
            continue  # reachable at the previous sample's θs: no interval needed
        interval = manifold.feasible_interval(target, near=hint)
        if interval is not None and hint is not None:
            hint = 0.5 * (interval.low + interval.high)
        if interval is None:
            raise InfeasibleProblemError(
                f"{scene.path}: the path leaves the reach of robot {robot.name!r} at t = {t:.4g} s, "
                f"point {_fmt(point, scene.scale)} {scene.unit}: no feasible self-motion interval")
