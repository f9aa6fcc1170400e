"""What a lean floor reads of a problem: plain arrays and the libraries' own model objects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass
class LeanInputs:
    """One problem as plain data (SI units).

    Attributes:
        robot: the robot's registry name (picks a floor's closed form: ``planar3r``, ``panda``,
            ``ur5-rail``; any other has none).
        model: the Pinocchio model (a copy).
        geometry: robot collision geometry plus obstacles with the robot–obstacle pairs (a clone);
            every pair's ``first`` is the robot's, ``second`` an obstacle fixed in the world.
        frame: task frame id in ``model``.
        task_space: ``xy``, ``xyz`` or ``pose``.
        q0: start configuration (rad, m).
        times: sample times (s), K.
        targets: per sample, the target: a position array (2 or 3) or, for ``pose``, ``(R, p)``.
        start: the target at the path's start (what ``ẋ`` of the first sample is taken from).
        criterion_offsets: per pair, the offset added to its distance in ``d_min`` (m; inf for a pair
            outside the criterion).
        k_p, lam: Eq. 5's gain (1/m²) and threshold (m).
        q_lower, q_upper, v_max: joint position limits (rad, m) and velocity limits (rad/s, m/s).
        self_motion: indices into q of the self-motion variable θs for the task space.
    """

    robot: str
    model: pin.Model
    geometry: pin.GeometryModel
    frame: int
    task_space: str
    q0: np.ndarray
    times: np.ndarray
    targets: list
    start: object
    criterion_offsets: np.ndarray
    k_p: float
    lam: float
    q_lower: np.ndarray
    q_upper: np.ndarray
    v_max: np.ndarray
    self_motion: tuple[int, ...]
