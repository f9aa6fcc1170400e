"""A UR5 on a linear rail along the world x axis (7 DOF): ``urdf/ur5_rail.urdf``.

The spatial counterpart of the paper's §4 mobile manipulator: the rail position (m, joint ``rail``) is
the self-motion variable of the full-pose task of ``tool0``; the arm's six joints follow from the UR5's
closed-form inverse kinematics (:mod:`ur5_ik`, up to eight branches). The arm's base_link sits on a
pedestal 0.5 m above the rail's carriage.

Collision geometry: one capsule per link, fitted to example-robot-data's UR5 collision meshes
(``ur_description/meshes/ur5/collision/*.stl``): the capsule axis is the principal axis of the mesh's
vertices, centred in the perpendicular plane, the radius and the end points those of the smallest-volume
capsule along that axis that encloses every vertex; end points rounded to 1 mm and the radius rounded
up, plus 2 mm (``tests/test_spatial_arms.py`` checks that every vertex lies inside). The pedestal is a
capsule of radius 0.075 m from 0.1 m to 0.5 m above the rail.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.robots.base import ManifoldPoint, Robot, SearchedPoseManifold, segment_capsule
from redbench.robots.ur5_ik import SOLUTIONS, ur5_ik, ur5_ik_many

URDF = Path(__file__).parent / "urdf" / "ur5_rail.urdf"
ARM_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
              "wrist_3_joint")
LIMIT_TOLERANCE = 1e-10  # rad: an arm joint this far past its limit by rounding is put on it
DH_BASE = pin.SE3(np.diag([-1.0, -1.0, 1.0]), np.zeros(3))  # base_link → the DH base frame: Rz(π)
# (link, joint, start, end, radius): capsules in the joint's frame (m), see the module docstring
CAPSULES = (
    ("pedestal", "rail", (0.0, 0.0, 0.1), (0.0, 0.0, 0.5), 0.075),
    ("base_link", "rail", (-0.001, -0.036, 0.509), (0.0, 0.0, 0.509), 0.077),
    ("shoulder_link", "shoulder_pan_joint", (-0.001, 0.006, 0.0), (-0.001, 0.006, -0.007), 0.090),
    ("upper_arm_link", "shoulder_lift_joint", (0.0, 0.002, 0.0), (-0.001, 0.002, 0.426), 0.092),
    ("forearm_link", "elbow_joint", (0.0, 0.025, 0.005), (0.001, -0.010, 0.392), 0.072),
    ("wrist_1_link", "wrist_1_joint", (0.0, 0.090, -0.009), (0.001, 0.088, 0.010), 0.059),
    ("wrist_2_link", "wrist_2_joint", (0.001, 0.010, 0.090), (0.0, -0.009, 0.092), 0.059),
    ("wrist_3_link", "wrist_3_joint", (0.0, 0.064, 0.0), (0.0, 0.064, 0.002), 0.044),
)


class RailPoseManifold(SearchedPoseManifold):
    """``q = G(T, x_rail, branch)``: the rail at ``x_rail``, the arm by the UR5's closed-form IK on
    ``branch`` (0…7). Each arm angle is taken as the ``θ + 2πk`` nearest to ``near``'s (the previous
    configuration; without it, the one in [−π, π]), moved by 2π into the joint limits if outside. The
    feasible rail set of a pose on a branch is found by :func:`scanned_pieces` (a scan every 1 mm, suspect
    strides scanned again, ends bisected to 1e-10 m)."""

    self_motion = (0,)
    branches = SOLUTIONS

    def __init__(self, model: pin.Model, frame_id: int):
        super().__init__(model, frame_id)
        self.limits = list(zip(self.lower.tolist(), self.upper.tolist()))
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        base_at_zero = data.oMf[model.getFrameId("base_link")]
        self.to_dh = DH_BASE.rotation.T @ base_at_zero.rotation.T
        self.base_origin = base_at_zero.translation.copy()

    def _flange_in_dh(self, target: pin.SE3, rail: float) -> tuple[np.ndarray, np.ndarray]:
        """``T06 = Rz(π)⁻¹ · base(0)⁻¹ · Tx(−x) · T``: the target in the DH base frame, ``(R, p)``."""
        to_dh = self.to_dh
        return to_dh @ target.rotation, to_dh @ (target.translation - self.base_origin - np.array([rail, 0.0, 0.0]))

    def configuration(self, target: pin.SE3, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        rail = float(np.atleast_1d(theta_s)[0])
        if not self.lower[0] <= rail <= self.upper[0]:
            return ManifoldPoint(None, False)
        arm = ur5_ik(*self._flange_in_dh(target, rail), branch)
        if arm is None:
            return ManifoldPoint(None, False)
        q = [rail]
        for j, angle in enumerate(arm, start=1):
            if near is not None:  # the equivalent angle nearest to near's
                angle += 2 * math.pi * round((float(near[j]) - angle) / (2 * math.pi))
            low, high = self.limits[j]
            if angle < low - LIMIT_TOLERANCE:
                angle += 2 * math.pi
            elif angle > high + LIMIT_TOLERANCE:
                angle -= 2 * math.pi
            if not low - LIMIT_TOLERANCE <= angle <= high + LIMIT_TOLERANCE:
                return ManifoldPoint(None, False)
            q.append(min(high, max(low, angle)))  # a joint past its limit by rounding is put on it
        return ManifoldPoint(np.array(q), True)

    def configurations(self, target: pin.SE3, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """:meth:`configuration` at every rail position of ``thetas`` (M,) at once, with the row of ``near``
        (M × 7) beside each: the flange ``p_DH(x) = p_DH(0) − x · to_dh[:, 0]`` moves linearly with the rail, the
        arm by :func:`ur5_ik_many`, each angle taken as in :meth:`configuration`. M × 7, NaN rows where
        infeasible."""
        rail = np.asarray(thetas, float)
        rotation, origin = self._flange_in_dh(target, 0.0)
        arm = ur5_ik_many(rotation, origin[None, :] - rail[:, None] * self.to_dh[:, 0][None, :], branch)
        if near is not None:
            arm = arm + 2 * math.pi * np.round((np.asarray(near, float)[:, 1:] - arm) / (2 * math.pi))
        low, high = self.lower[1:] - LIMIT_TOLERANCE, self.upper[1:] + LIMIT_TOLERANCE
        arm = np.where(arm < low, arm + 2 * math.pi, np.where(arm > high, arm - 2 * math.pi, arm))
        inside = np.all((arm >= low) & (arm <= high), axis=1) & (rail >= self.lower[0]) & (rail <= self.upper[0])
        q = np.column_stack([rail, np.clip(arm, self.lower[1:], self.upper[1:])])
        q[~inside] = np.nan  # NaN rows compare False: outside
        return q


def build() -> Robot:
    """Load the UR5 on its rail with the fitted capsules (no robot–robot pairs)."""
    model = pin.buildModelFromUrdf(str(URDF))
    geometry = pin.GeometryModel()
    for link, joint, start, end, radius in CAPSULES:
        geometry.addGeometryObject(segment_capsule(link, model, joint, np.array(start), np.array(end), radius))
    tool = model.getFrameId("tool0")
    return Robot(
        name="ur5-rail",
        model=model,
        collision_model=geometry,
        task_frame="tool0",
        task_spaces=("pose",),
        self_motion_joints={"pose": ("rail",)},
        manifolds={"pose": RailPoseManifold(model, tool)},
        planar=False,
        draw_frames=("carriage", "base_link", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                     "wrist_2_joint", "wrist_3_joint", "tool0"),
        urdf_path=str(URDF),
        visual_source=ur5_visual_source(),
    )


def ur5_visual_source() -> str:
    """example-robot-data's UR5 URDF, whose link meshes the replay draws on the rail's arm (the links have the
    same names and, the joints being copied from it, the same frames)."""
    from example_robot_data.robots_loader import getModelPath

    relative = "ur_description/urdf/ur5_robot.urdf"
    return str(Path(getModelPath(relative)) / relative)
