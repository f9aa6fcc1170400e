"""The interface every method implements, built-in or plugin.

A method is configured with its parameters (validated at construction), handed a
:class:`~redbench.problem.problem.Problem` and q0 once (``reset``), then asked step by step for the next
configuration given the next path sample (``step(target, t, dt)``). It returns a
configuration only: the harness measures error and time.
"""

from __future__ import annotations

import importlib.util
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from redbench.errors import ParameterError

__all__ = ["PERIOD_PARAM", "Method", "Param", "Requirements"]


@dataclass(frozen=True)
class Param:
    """A method parameter: type (float, int, str, bool), default, unit and valid range.

    Attributes:
        name: the key in ``method.p`` and in a matrix's ``[groups.params.METHOD]``.
        type: ``float`` (an int is accepted and converted), ``int``, ``str`` or ``bool``.
        default: the value used when neither the scene nor the matrix sets one.
        unit: shown by ``redbench list methods`` (SI: m, rad, s).
        doc: one line for ``redbench list methods``.
        low, high: inclusive bounds (None: unbounded).
        choices: the valid values of a ``str`` parameter (None: any).
        optional: None is a valid value.
    """

    name: str
    type: type
    default: Any
    unit: str = ""
    doc: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    optional: bool = False  # None allowed

    def validate(self, method: str, value: Any) -> Any:
        if value is None and self.optional:
            return None
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.type) or (self.type is not bool and isinstance(value, bool)):
            raise ParameterError(f"method {method!r}: parameter {self.name!r} must be {self.type.__name__}, "
                                 f"got {value!r}")
        if self.type is float and not math.isfinite(value):
            raise ParameterError(f"method {method!r}: parameter {self.name!r} must be finite, got {value!r}")
        if self.low is not None and value < self.low or self.high is not None and value > self.high:
            raise ParameterError(f"method {method!r}: parameter {self.name!r} = {value!r} is outside "
                                 f"[{self.low}, {self.high}]")
        if self.choices is not None and value not in self.choices:
            raise ParameterError(f"method {method!r}: parameter {self.name!r} = {value!r} is not one of: "
                                 f"{', '.join(map(str, self.choices))}")
        return value

    def describe(self) -> str:
        rng = f" in [{self.low}, {self.high}]" if self.low is not None or self.high is not None else ""
        ch = f" one of {', '.join(map(str, self.choices))}" if self.choices else ""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.name} = {self.default!r}{unit}{rng}{ch}: {self.doc}"


PERIOD_PARAM = Param("period", float, None, "s", "sampling period (None: the scene's samples)", low=1e-6,
                     optional=True)
"""Declare this in ``params`` to let a matrix run the method at its own sampling period: the
harness then resamples the path at ``period`` seconds (``Problem.samples_at``), steps the method
at those samples with ``dt = period`` and measures it there. Without it, or with None, the method
is stepped at the scene's own samples."""


@dataclass(frozen=True)
class Requirements:
    """What a method needs to run on a problem; ``Method.cannot_run`` checks it and the runner
    stores a cell that cannot run as ``skipped`` with the reason.

    Attributes:
        analytic_manifold: needs ``problem.robot.manifold(problem.task_space)`` (paper §3.1, §4).
        task_spaces: the task spaces it can track (``"xy"``, ``"xyz"``, ``"pose"``); None: all.
        dependencies: importable module names (optional dependencies such as ``"pink"``).
        install_hint: how to get them, appended to the reason a missing one gives.
        urdf: needs the robot as a URDF file (``robot.urdf_path``): a robot read from MJCF has none.
        self_motion: needs a self-motion variable for the task (a spare joint, or an analytic manifold): a robot
            whose task leaves no joint free has none.
    """

    analytic_manifold: bool = False
    self_motion: bool = False
    urdf: bool = False
    task_spaces: tuple[str, ...] | None = None
    dependencies: tuple[str, ...] = ()
    install_hint: str = ""


class Method(ABC):
    """Base class of all methods. Subclasses set ``name``, ``params`` and ``requires``.

    Class attributes:
        name: the registry name (``redbench list methods``, matrices, the store).
        summary: one line shown by ``redbench list methods`` and in reports.
        departures: for a method that wraps a library (a peer), each place where its set-up departs from the
            library's documented defaults or examples, and why (shown in reports); empty where none.
        like_for_like: where the method has a rule the peers lack, the parameters of its like-for-like row and
            what each row answers, ``({"param": value}, "sentence")``; the reports print both rows side by side
            (None where there is no such rule).
        params: the parameters, validated at construction into ``self.p`` (name → value).
        requires: what the method needs (:class:`Requirements`).

    The harness calls, per cell: ``Method(**params)``, ``cannot_run(problem)``,
    ``reset(problem, q0)`` once, then ``step(target, t, dt)`` for every path sample after the
    first, in order. A fresh instance is made for every run, so state kept on ``self`` between
    steps is the method's own.
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    departures: ClassVar[tuple[str, ...]] = ()
    like_for_like: ClassVar[tuple[dict, str] | None] = None
    params: ClassVar[tuple[Param, ...]] = ()
    requires: ClassVar[Requirements] = Requirements()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A class whose ``Param`` default fails its own declaration (type, range, choices) is refused where it
        is defined, naming the class and the parameter (not later, blamed on a matrix key)."""
        super().__init_subclass__(**kwargs)
        for spec in cls.params:
            try:
                spec.validate(cls.name or cls.__qualname__, spec.default)
            except ParameterError as exc:
                raise ParameterError(f"class {cls.__name__} (module {cls.__module__}): the default of parameter "
                                     f"{spec.name!r} fails its own declaration: {exc}") from None

    def __init__(self, **params: Any):
        known = {p.name: p for p in self.params}
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ParameterError(f"method {self.name!r}: unknown parameter {unknown[0]!r}; valid: "
                                 f"{', '.join(known) or '(none)'}")
        self.p = {name: spec.validate(self.name, params.get(name, spec.default)) for name, spec in known.items()}

    @classmethod
    def cannot_run(cls, problem) -> str | None:
        """Why this method cannot run on ``problem`` (None if it can)."""
        req = cls.requires
        if req.task_spaces is not None and problem.task_space not in req.task_spaces:
            return f"needs task space {' or '.join(req.task_spaces)}, scene has {problem.task_space}"
        if req.analytic_manifold and problem.robot.manifold(problem.task_space) is None:
            return f"needs an analytic self-motion manifold; robot {problem.robot.name!r} has none"
        if req.self_motion and problem.robot.manifold(problem.task_space) is None and \
                not problem.robot.self_motion_joints.get(problem.task_space):
            return (f"needs a self-motion variable; robot {problem.robot.name!r} has no spare joint for the "
                    f"{problem.task_space} task")
        if req.urdf and not str(problem.robot.urdf_path).lower().endswith(".urdf"):
            return (f"reads the robot's URDF; robot {problem.robot.name!r} comes from "
                    f"{Path(str(problem.robot.urdf_path)).name or 'no file'}, not a URDF")
        for dep in req.dependencies:
            if importlib.util.find_spec(dep) is None:
                return f"needs the optional dependency {dep!r}" + (f" ({req.install_hint})" if req.install_hint else "")
        return None

    def diagnostics(self) -> dict[str, float]:
        """Counters the method reports about its own run (say, correction iterations), read once
        after the first run of a cell and stored beside the harness's metrics, marked as reported by
        the method. Never a measurement: error, distances and time are the harness's."""
        return {}

    @property
    def period(self) -> float | None:
        """The method's own sampling period (s), or None to use the scene's samples: the value of
        its ``period`` parameter (:data:`PERIOD_PARAM`) if it declares one."""
        return self.p.get("period")

    @abstractmethod
    def reset(self, problem, q0: np.ndarray) -> None:
        """Start on ``problem`` (a :class:`~redbench.problem.problem.Problem`) from configuration
        ``q0`` (rad for revolute joints, m for prismatic ones; a copy, yours to keep).

        The path starts at ``problem.target(problem.path.start)``, the task point at q0."""

    @abstractmethod
    def step(self, target, t: float, dt: float) -> np.ndarray:
        """The next configuration (shape ``(robot.nq,)``, rad/m), given the next target, its time
        ``t`` (s) and the time since the previous sample ``dt`` (s).

        ``target`` is ``problem.target(point, rotation)``: a numpy vector for the ``xy`` (2, m) and
        ``xyz`` (3, m) tasks, a ``pinocchio.SE3`` for ``pose`` (its orientation the path's at that
        sample). Raise :class:`~redbench.errors.MethodFailure`
        when no configuration can be given: the cell is stored as ``failed`` with the message."""
