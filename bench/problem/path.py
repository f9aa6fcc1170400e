"""End-point paths: lines and circular arcs joined into a polyline, walked at uniform speed.

A path starts at the task point at q0. Segments (lengths in m, angles in rad):

* ``Line(end)``: straight to ``end``;
* ``Arc(centre, angle, normal)``: rotation of the current point about the axis through
  ``centre`` along the unit ``normal`` by ``angle`` (right-handed; negative is clockwise
  seen from the normal's tip).

``point(s)`` is the point at arc length s; the path is walked at uniform speed
``v = L / T`` over its duration T, so the sample at time t is ``point(v t)``.

Orientation (``pose`` tasks): the path starts at the task frame's orientation at q0, ``R_0``; a
segment may turn it by ``angle`` (rad) about a world ``axis`` (unit), spread uniformly over its
length: within segment i at arc length σ of its L_i, ``R = exp3(axis_i · angle_i · σ / L_i) R_i``,
``R_{i+1} = exp3(axis_i · angle_i) R_i`` (a rotation about a fixed world axis at constant rate).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Line:
    start: np.ndarray
    end: np.ndarray

    @cached_property
    def length(self) -> float:
        return float(np.linalg.norm(self.end - self.start))

    def point(self, s: float) -> np.ndarray:
        """Point at arc length s (m) from the start: ``start + s·(end − start)/L``."""
        if self.length == 0.0:
            return self.start.copy()
        return self.start + (self.end - self.start) * (s / self.length)


@dataclass(frozen=True)
class Arc:
    start: np.ndarray
    centre: np.ndarray
    normal: np.ndarray
    angle: float

    @cached_property
    def radius(self) -> float:
        r = self.start - self.centre
        return float(np.linalg.norm(r - self.normal * (r @ self.normal)))

    @cached_property
    def length(self) -> float:
        return abs(self.angle) * self.radius

    @cached_property
    def _rodrigues_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``r = start − centre``, ``n × r`` and ``n (n·r)``: the constant parts of ``point``."""
        r = self.start - self.centre
        n = self.normal
        return r, np.cross(n, r), n * (n @ r)

    def point(self, s: float) -> np.ndarray:
        """Rodrigues rotation of ``start − centre`` about ``normal`` by ``angle·s/L``."""
        phi = self.angle * (s / self.length) if self.length else 0.0
        r, n_cross_r, n_dot = self._rodrigues_terms
        rotated = r * np.cos(phi) + n_cross_r * np.sin(phi) + n_dot * (1 - np.cos(phi))
        return self.centre + rotated

    @cached_property
    def end(self) -> np.ndarray:
        return self.point(self.length)


Segment = Line | Arc


def chain(start: np.ndarray, specs) -> tuple[Segment, ...]:
    """Segments joined end to start, from ``start``: for each spec (``type``, and ``to`` for a line or
    ``centre``, ``normal``, ``angle`` for an arc, 3-D points, any one unit) a :class:`Line` to ``to`` or
    an :class:`Arc` about ``centre``, each starting at the previous one's end."""
    segments, current = [], start
    for spec in specs:
        segment = Line(current, spec.to) if spec.type == "line" else Arc(current, spec.centre, spec.normal, spec.angle)
        segments.append(segment)
        current = segment.end
    return tuple(segments)


@dataclass(frozen=True)
class Turn:
    """The orientation change over one segment: ``angle`` (rad) about the world unit ``axis``."""

    axis: np.ndarray
    angle: float

    def rotation(self, fraction: float) -> np.ndarray:
        """``exp3(axis · angle · fraction)``, a 3×3 rotation matrix."""
        return pin.exp3(self.axis * (self.angle * fraction))


NO_TURN = Turn(np.array([0.0, 0.0, 1.0]), 0.0)


@dataclass(frozen=True)
class PathSamples:
    """Path samples: ``times`` (s, shape N), ``points`` (m, shape N×3) and, for paths with an
    orientation, ``rotations`` (N×3×3; None for position paths)."""

    times: np.ndarray
    points: np.ndarray
    rotations: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.times)

    @property
    def period(self) -> float:
        """Sampling period (s): the spacing of the sample times."""
        return float(self.times[1] - self.times[0]) if len(self.times) > 1 else 0.0


@dataclass(frozen=True)
class Path:
    """A polyline of segments walked at uniform speed over ``duration`` seconds; with a
    ``start_rotation`` it carries an orientation too, turned per segment by ``turns``."""

    segments: tuple[Segment, ...]
    duration: float
    parts: int
    start_rotation: np.ndarray | None = None
    turns: tuple[Turn, ...] = ()

    @cached_property
    def length(self) -> float:
        """Total length (m)."""
        return float(sum(seg.length for seg in self.segments))

    @property
    def start(self) -> np.ndarray:
        return self.segments[0].start

    @property
    def end(self) -> np.ndarray:
        return self.segments[-1].end

    def point_at_length(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        for seg in self.segments:
            if s <= seg.length or seg is self.segments[-1]:
                return seg.point(min(s, seg.length))
            s -= seg.length
        raise AssertionError("unreachable")

    def point_at_time(self, t: float) -> np.ndarray:
        """Point at time t (s): uniform speed ``L/T`` along the path."""
        return self.point_at_length(self._length_at(t))

    def _length_at(self, t: float) -> float:
        return self.length * min(max(t / self.duration, 0.0), 1.0)

    def rotation_at_length(self, s: float) -> np.ndarray:
        """Orientation (3×3) at arc length s (m); see the module docstring. Requires ``start_rotation``."""
        rotation = np.array(self.start_rotation, dtype=float)
        s = min(max(s, 0.0), self.length)
        for seg, turn in zip(self.segments, self.turns or (NO_TURN,) * len(self.segments)):
            if s >= seg.length and seg is not self.segments[-1]:
                rotation = turn.rotation(1.0) @ rotation
                s -= seg.length
                continue
            fraction = min(s / seg.length, 1.0) if seg.length else 1.0
            return turn.rotation(fraction) @ rotation
        return rotation

    def samples(self, parts: int | None = None) -> PathSamples:
        """``parts + 1`` samples at times ``i·T/parts`` (the scene's own parts by default)."""
        parts = self.parts if parts is None else parts
        times = np.linspace(0.0, self.duration, parts + 1)
        points = np.array([self.point_at_time(t) for t in times])
        if self.start_rotation is None:
            return PathSamples(times, points)
        return PathSamples(times, points, np.array([self.rotation_at_length(self._length_at(t)) for t in times]))

    def resampled(self, period: float) -> PathSamples:
        """Samples at a method's own sampling period (s): ``round(T/period)`` parts."""
        parts = max(1, int(round(self.duration / period)))
        return self.samples(parts)
