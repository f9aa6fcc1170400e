"""The interface every method implements, built-in or plugin.

A method is configured with its parameters (validated at construction), handed a
:class:`~redbench.problem.problem.Problem` and q0 once (``reset``), then asked step by step for the next
configuration given the next path sample (``step(target, t, dt)``). It returns a
configuration only: the harness measures error and time.
"""

from __future__ import annotations

import importlib.util
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from redbench.errors import ParameterError


@dataclass(frozen=True)
class Param:
    """A method parameter: type (float, int, str, bool), default, unit and valid range."""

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


@dataclass(frozen=True)
class Requirements:
    """What a method needs to run on a problem."""

    analytic_manifold: bool = False
    task_spaces: tuple[str, ...] | None = None
    dependencies: tuple[str, ...] = ()


class Method(ABC):
    """Base class of all methods. Subclasses set ``name``, ``params`` and ``requires``."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    requires: ClassVar[Requirements] = Requirements()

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
        for dep in req.dependencies:
            if importlib.util.find_spec(dep) is None:
                return f"needs the optional dependency {dep!r}"
        return None

    @property
    def period(self) -> float | None:
        """The method's own sampling period (s), or None to use the scene's samples."""
        return self.p.get("period")

    @abstractmethod
    def reset(self, problem, q0: np.ndarray) -> None:
        """Start on ``problem`` from configuration ``q0`` (rad, m)."""

    @abstractmethod
    def step(self, target, t: float, dt: float) -> np.ndarray:
        """The next configuration, given the next target (task-space vector or ``pin.SE3``),
        its time t (s) and the sampling period dt (s)."""
