"""The peers' shared sub-stepping loop and the world position a position task asks for."""

from __future__ import annotations

import math

import numpy as np

from redbench import Method, interpolate_target


class SubSteppedPeer(Method):
    """A peer driven at its own internal period ``substep`` (s), as the QP IK: a sample longer than it is split into
    ``n = ⌈dt/substep⌉`` sub-steps towards targets interpolated from the previous sample's (``interpolate_target``).
    A subclass sets ``self.problem`` and ``self.previous`` (the path's start target) in ``reset`` and implements
    ``sub_step(goal, t, dt)`` and ``current()`` (its configuration, in the robot's joint order)."""

    def step(self, target, t: float, dt: float) -> np.ndarray:
        n = max(1, math.ceil(dt / self.p["substep"] - 1e-9))
        for j in range(1, n + 1):
            goal = target if j == n else interpolate_target(self.problem, self.previous, target, j / n)
            self.sub_step(goal, t - dt + j * dt / n, dt / n)
        self.previous = target
        return self.current()

    def sub_step(self, goal, t: float, dt: float) -> None:
        raise NotImplementedError

    def current(self) -> np.ndarray:
        raise NotImplementedError


def task_position(start_translation: np.ndarray, target) -> np.ndarray:
    """The world position a position task asks for: the target's coordinates, the rest (an ``xy``
    task's height) held at q0's."""
    position = np.array(start_translation, float)
    position[: len(target)] = target
    return position
