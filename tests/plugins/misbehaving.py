"""Fault-injecting test plugins: methods that return bad numbers or change what they were handed.

Each follows the path exactly where it behaves (q from the analytic manifold at θ1 of q0), so a
clean run of it is ok; the harness must catch the misbehaviour, never store it as a good result.
"""

import numpy as np

from redbench import Method, Param, Requirements


class _Tracker(Method):
    requires = Requirements(analytic_manifold=True)
    params = (Param("at", int, 3, "", "the step at which to misbehave", low=1),)

    def reset(self, problem, q0):
        self.problem, self.q, self.k = problem, np.array(q0, float), 0
        self.manifold = problem.robot.manifold(problem.task_space)
        self.branch = self.manifold.branch_of(self.q)

    def track(self, target):
        self.k += 1
        point = self.manifold.configuration(target, self.q[:1], self.branch)
        self.q = point.q if point.feasible else self.q
        return self.q.copy()


class ReturnsNaN(_Tracker):
    name = "returns-nan"

    def step(self, target, t, dt):
        q = self.track(target)
        return np.full_like(q, np.nan) if self.k == self.p["at"] else q


class ReturnsWrongShape(_Tracker):
    name = "wrong-shape"

    def step(self, target, t, dt):
        q = self.track(target)
        return q[:2] if self.k == self.p["at"] else q


class ReturnsHuge(_Tracker):
    """Finite configurations whose velocities overflow: a metric comes out infinite."""

    name = "returns-huge"

    def step(self, target, t, dt):
        q = self.track(target)
        return np.full_like(q, 1e308 * (-1) ** self.k) if self.k >= self.p["at"] else q


class WidensLimits(_Tracker):
    name = "widens-limits"

    def step(self, target, t, dt):
        self.problem.robot.model.upperPositionLimit[:] = 18.14
        return self.track(target)


class ShrinksObstacle(_Tracker):
    name = "shrinks-obstacle"

    def step(self, target, t, dt):
        for g in self.problem.geometry_model.geometryObjects:
            if g.name.startswith("obstacle:"):
                g.geometry.radius = 1e-6
        return self.track(target)


class ReplacesCriterion(_Tracker):
    name = "replaces-criterion"

    def step(self, target, t, dt):
        self.problem.criterion = type(self.problem.criterion)(0.0, 1e-9)
        return self.track(target)


class EditsOffsets(_Tracker):
    name = "edits-offsets"

    def step(self, target, t, dt):
        self.problem.distance_model.pair_offsets[:] = 1.0
        return self.track(target)
