"""The KUKA LBR iiwa 14 R820 (7 DOF) on its arm-angle manifold.

The model is ``pybullet_data/kuka_iiwa/model.urdf`` (shipped in the ``pybullet`` wheel; BSD-3-Clause,
Krug & Stoyanov, AASS Research Center, Örebro University, from the ``lbr_iiwa`` xacro): link lengths 0.36,
0.42, 0.40 m (KUKA's iiwa 14 R820), joint ranges KUKA's. The task frame ``iiwa_flange`` is added 0.045 m
along link 7's z axis, 0.126 m from the wrist centre (KUKA's media flange). Velocity limits are KUKA's
published axis speeds (``limits/iiwa.toml``), not the URDF's 10 rad/s placeholder. The URDF writes π/2 and π
to 11 digits (5e-12 rad short); the joint placements' rotations are snapped to the exact right angles they
stand for, so the closed form reproduces Pinocchio's FK to rounding.

Collision geometry: each link's collision mesh (``kuka_iiwa/meshes/link_*.stl``) as one capsule fitted by
the rule of :mod:`capsule_fit` (every vertex inside, plus a 2 mm margin), as for robots named inline.

Self-motion: for ``pose`` the arm angle ψ (rad) of :mod:`iiwa_ik`, the elbow's angle about the shoulder–wrist
line from Shimizu's reference plane (θ3 = 0); its manifold :class:`ArmAngleManifold` has 8 branches (shoulder,
elbow, wrist signs). ψ is not a joint: the manifold gives ``coordinate(q)`` and the range [−π, π]. For
``xyz``, joints 3, 5, 6, 7 (a numeric manifold), as for the Panda. The numeric manifold of ``pose`` (a
method's ``manifold = "numeric"``) locks joint 3.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from redbench.robots.base import ManifoldPoint, Robot, SearchedPoseManifold
from redbench.robots.capsule_fit import capsules_from_meshes
from redbench.robots.iiwa_ik import BRANCHES, arm_angle, arm_angle_gradient, iiwa_ik, iiwa_ik_many, signs_branch

FLANGE_OFFSET = 0.045  # m along link 7's z: the flange, 0.126 m from the wrist centre
CAPSULE_MARGIN = 0.002  # m
SNAP = 1e-9  # a joint placement's rotation entry this close to 0 or ±1 is that exactly
SINGULAR_RATIO = 1e-10  # σ_min/σ_max of the task Jacobian below this: no tangent


def model_dir() -> Path:
    """``pybullet_data/kuka_iiwa``, where the URDF and its meshes are."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "kuka_iiwa"


class ArmAngleManifold(SearchedPoseManifold):
    """``q = G(T, ψ, branch)`` for the iiwa's ``pose`` task: :func:`iiwa_ik` (closed form). θs is the arm angle
    ψ ∈ [−π, π] (``coordinate``), not a joint; the feasible ψ set of a pose on a branch comes from
    :func:`scanned_pieces` (every 1 mrad through :meth:`configurations`, suspect strides scanned again, ends
    bisected to 1e-10 rad); the branch of q is the signs of θ2, θ4, θ6; the tangent is the task Jacobian's null
    vector scaled to ``dψ = 1`` (:meth:`tangent`)."""

    self_motion = ()
    dimension = 1
    branches = BRANCHES

    def __init__(self, model: pin.Model, frame_id: int, d_wf: float):
        super().__init__(model, frame_id)
        self.d_wf = d_wf
        self.shoulder, self.elbow, self.wrist = (model.getJointId(f"lbr_iiwa_joint_{i}") for i in (2, 4, 6))

    def coordinate(self, q: np.ndarray) -> np.ndarray:
        """ψ of q (1,): the elbow (joint 4's origin) about the line from the shoulder (joint 2's) to the wrist
        (joint 6's); NaN where undefined (the elbow on that line)."""
        pin.forwardKinematics(self.model, self.data, np.asarray(q, float))
        psi = arm_angle(*(self.data.oMi[j].translation for j in (self.shoulder, self.elbow, self.wrist)))
        return np.array([math.nan if psi is None else psi])

    def coordinate_bounds(self) -> tuple[float, float]:
        return -math.pi, math.pi

    def configuration(self, target: pin.SE3, theta_s: np.ndarray, branch: int,
                      near: np.ndarray | None = None) -> ManifoldPoint:
        q = iiwa_ik(target.rotation, target.translation, float(np.atleast_1d(theta_s)[0]), branch, self.d_wf,
                    self.lower, self.upper, near)
        return ManifoldPoint(q, q is not None)

    def configurations(self, target: pin.SE3, thetas: np.ndarray, branch: int,
                       near: np.ndarray | None = None) -> np.ndarray:
        """:meth:`configuration` at every ψ of ``thetas`` (M,) at once: M × 7, NaN rows where infeasible (every
        joint's range is under 2π; ``near``, M × 7, only picks θ1 and θ5 on the shoulder and wrist singular sets)."""
        return iiwa_ik_many(target.rotation, target.translation, thetas, branch, self.d_wf, self.lower, self.upper,
                            near)

    def branch_of(self, q: np.ndarray) -> int:
        return signs_branch(float(q[1]), float(q[3]), float(q[5]))

    def tangent(self, q: np.ndarray) -> np.ndarray | None:
        """``dq/dψ`` at q: the null vector n of the 6 × 7 task Jacobian (its last right singular vector) over
        ``dψ/dt`` along it, ``∂ψ/∂E · J_E n`` (J_E the elbow's position Jacobian, ``∂ψ/∂E`` of
        :func:`arm_angle_gradient`: S and W are fixed along the manifold); None at a singular configuration."""
        q = np.asarray(q, float)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        _, sigma, vt = np.linalg.svd(J)
        if sigma[-1] < SINGULAR_RATIO * sigma[0]:
            return None
        n = vt[-1]
        gradient = arm_angle_gradient(self.data.oMi[self.elbow].translation, self.data.oMi[self.wrist].translation)
        if gradient is None:
            return None
        J_e = pin.getJointJacobian(self.model, self.data, self.elbow, pin.LOCAL_WORLD_ALIGNED)[:3]
        rate = float(gradient @ (J_e @ n))
        if abs(rate) < 1e-12:
            return None
        return n / rate


def build() -> Robot:
    """Load the iiwa from pybullet_data with its flange frame, KUKA's velocity limits and fitted capsules."""
    from redbench.robots.limits import robot_limits

    urdf = model_dir() / "model.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    for j, placement in enumerate(model.jointPlacements):  # the URDF's 1.57079632679 is π/2 less 5e-12
        rotation = np.array(placement.rotation)
        rotation = np.where(np.abs(rotation - np.round(rotation)) < SNAP, np.round(rotation), rotation)
        model.jointPlacements[j] = pin.SE3(rotation, np.array(placement.translation))
    link7 = model.getFrameId("lbr_iiwa_link_7")
    model.addFrame(pin.Frame("iiwa_flange", model.getJointId("lbr_iiwa_joint_7"), link7,
                             pin.SE3(np.eye(3), np.array([0.0, 0.0, FLANGE_OFFSET])), pin.FrameType.OP_FRAME))
    model.velocityLimit = robot_limits("iiwa", model.nq).velocity
    meshes = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.COLLISION, package_dirs=[str(urdf.parent)])
    geometry = capsules_from_meshes(model, meshes, CAPSULE_MARGIN)
    flange = model.getFrameId("iiwa_flange")
    wrist_to_flange = float(np.linalg.norm(model.jointPlacements[7].translation)) + FLANGE_OFFSET
    return Robot(
        name="iiwa",
        model=model,
        collision_model=geometry,
        task_frame="iiwa_flange",
        task_spaces=("pose", "xyz"),
        self_motion_joints={
            "pose": ("lbr_iiwa_joint_3",),
            "xyz": ("lbr_iiwa_joint_3", "lbr_iiwa_joint_5", "lbr_iiwa_joint_6", "lbr_iiwa_joint_7"),
        },
        manifolds={"pose": ArmAngleManifold(model, flange, wrist_to_flange)},
        planar=False,
        draw_frames=("lbr_iiwa_joint_1", "lbr_iiwa_joint_2", "lbr_iiwa_joint_4", "lbr_iiwa_joint_6", "iiwa_flange"),
        urdf_path=str(urdf),
    )
