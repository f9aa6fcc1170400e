"""Methods that break one rule each, for the conformance kit's tests (they track the path with
the analytic manifold where they behave, so only their one offence can fail them)."""

import os
import time

import numpy as np

from redbench import Method, Requirements


class _Tracker(Method):
    requires = Requirements(analytic_manifold=True)

    def reset(self, problem, q0):
        self.problem, self.q = problem, np.array(q0, float)
        self.manifold = problem.robot.manifold(problem.task_space)
        self.branch = self.manifold.branch_of(self.q)
        self.s = problem.robot.self_motion_indices(problem.task_space)[0]

    def step(self, target, t, dt):
        interval = self.manifold.feasible_interval(target, near=float(self.q[self.s]), branch=self.branch)
        theta = np.array([interval.clip(float(self.q[self.s])) if interval else self.q[self.s]])  # clip θs into reach
        point = self.manifold.configuration(target, theta, self.branch, near=self.q)
        self.q = point.q if point.feasible else self.q
        return self.offend(self.q.copy())

    def offend(self, q):
        return q


class Good(_Tracker):
    name = "kit-good"


class WrongShape(_Tracker):
    name = "kit-wrong-shape"

    def offend(self, q):
        return q[:2]


class ChangesQ0(_Tracker):
    name = "kit-changes-q0"

    def offend(self, q):
        self.problem.q0[0] += 0.1
        return q


class ChangesCriterion(_Tracker):
    name = "kit-changes-criterion"

    def offend(self, q):
        self.problem.criterion = type(self.problem.criterion)(self.problem.criterion.k_p * 2, 0.05)
        return q


class ChangesObstacle(_Tracker):
    name = "kit-changes-obstacle"

    def offend(self, q):
        self.problem.geometry_model.geometryObjects[-1].geometry.radius *= 0.5
        return q


class ChangesLimits(_Tracker):
    name = "kit-changes-limits"

    def offend(self, q):
        self.problem.robot.model.lowerPositionLimit[:] = -18.14
        return q


class ChangesDefaults(_Tracker):
    name = "kit-changes-defaults"

    def offend(self, q):
        self.problem.scene.method_defaults.setdefault("stepwise", {})["k"] = 1.0
        return q


class IgnoresTarget(_Tracker):
    name = "kit-ignores-target"

    def step(self, target, t, dt):
        return self.q.copy()


class SeededFromPid(_Tracker):
    name = "kit-seeded-from-pid"

    def offend(self, q):
        return q + 1e-9 * (os.getpid() % 97)


class NeverReturns(_Tracker):
    name = "kit-never-returns"

    def offend(self, q):
        time.sleep(3600)
