"""Typed access to the tables of an input file (scene, matrix), with the bounds every number must
meet: finite, within a stated range, of the stated type; each error is one line naming the file
and the dotted key."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from redbench.errors import InputFileError, SceneFileError

# Bounds checked before any work starts (docs/scenes.md, "Bounds"): a file past them is refused.
MAX_FILE_BYTES = 1 << 20
MAX_PARTS = 100_000
MAX_OBSTACLES = 1_000
MAX_SEGMENTS = 1_000
MAX_LENGTH_M = 100.0  # any coordinate or size, after conversion to metres
MAX_DURATION_S = 3_600.0
MAX_ANGLE_RAD = 100.0  # |q0|, arc angles, rpy
MAX_K_P = 1e12  # per unit² of the file
_ANGLE = re.compile(r"^\s*(?P<sign>[-+])?\s*(?P<num>\d+(\.\d*)?)?\s*\*?\s*pi\s*(/\s*(?P<den>\d+(\.\d*)?))?\s*$")


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


class TableReader:
    """Typed access to a TOML table; every error is an ``error`` (an :class:`InputFileError`
    subclass) naming the file and the dotted key."""

    def __init__(self, path: Path, table: dict, prefix: str = "", error: type[InputFileError] = SceneFileError):
        self.path, self.table, self.prefix, self.error = path, table, prefix, error

    def key(self, name: str) -> str:
        return f"{self.prefix}{name}"

    def fail(self, name: str | None, problem: str) -> InputFileError:
        return self.error(self.path, self.key(name) if name else (self.prefix.rstrip(".") or None), problem)

    def check_keys(self, allowed: set[str]) -> None:
        """Refuse unknown keys (typos such as ``exlude``), naming the valid ones."""
        unknown = sorted(set(self.table) - allowed)
        if unknown:
            raise self.fail(unknown[0], f"unknown key; valid keys: {', '.join(sorted(allowed))}")

    def has(self, name: str) -> bool:
        return name in self.table

    def get(self, name: str, default: Any = ...) -> Any:
        if name not in self.table:
            if default is not ...:
                return default
            raise self.fail(name, "missing")
        return self.table[name]

    def number(self, name: str, default: Any = ..., *, positive: bool = False, nonnegative: bool = False,
               high: float | None = None) -> float:
        """A finite number (int or float); ``positive``: > 0, ``nonnegative``: >= 0, ``high``: <= high."""
        value = self.get(name, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(name, f"expected a number, got {_shown(value)}")
        if not math.isfinite(value):
            raise self.fail(name, f"must be a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(name, f"must be > 0, got {value!r}")
        if nonnegative and value < 0:
            raise self.fail(name, f"must be >= 0, got {value!r}")
        if high is not None and value > high:
            raise self.fail(name, f"must be <= {high:g}, got {value!r}")
        return float(value)

    def integer(self, name: str, default: Any = ..., *, low: int, high: int) -> int:
        """An integer in ``[low, high]`` (a bool or float is refused)."""
        value = self.get(name, default)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise self.fail(name, f"expected an integer in [{low}, {high}], got {_shown(value)}")
        return value

    def string(self, name: str, default: Any = ...) -> str:
        value = self.get(name, default)
        if not isinstance(value, str):
            raise self.fail(name, f"expected a string, got {_shown(value)}")
        return value

    def strings(self, name: str, default: Any = ..., *, nonempty: bool = True) -> list[str]:
        """A list of strings (a bare string is refused, never read letter by letter)."""
        value = self.get(name, default)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value) or (nonempty and not value):
            raise self.fail(name, f"expected a {'non-empty ' if nonempty else ''}list of strings, got {_shown(value)}")
        return value

    def angle(self, name: str) -> float:
        """An angle (rad): a number or a string such as ``"pi/6"``, at most MAX_ANGLE_RAD in size."""
        value = self.get(name)
        try:
            angle = parse_angle_or_number(value)
        except ValueError as exc:
            raise self.fail(name, str(exc)) from None
        if abs(angle) > MAX_ANGLE_RAD:
            raise self.fail(name, f"|angle| must be <= {MAX_ANGLE_RAD:g} rad, got {value!r}")
        return angle

    def choice(self, name: str, options: tuple[str, ...], default: Any = ...) -> str:
        value = self.get(name, default)
        if not isinstance(value, str) or value not in options:
            raise self.fail(name, f"{_shown(value)} is not one of: {', '.join(options)}")
        return value

    def vector(self, name: str, sizes: tuple[int, ...], default: Any = ..., *, bound: float = MAX_ANGLE_RAD
               ) -> np.ndarray:
        """A list of finite numbers (or angle strings) of one of ``sizes``, each ``|v| <= bound``
        (in the file's units: the caller scales lengths)."""
        value = self.get(name, default)
        if not isinstance(value, list) or len(value) not in sizes:
            shown = f"a list of {len(value)}" if isinstance(value, list) else _shown(value)
            raise self.fail(name, f"expected a list of {' or '.join(map(str, sizes))} numbers, got {shown}")
        try:
            vector = np.array([parse_angle_or_number(v) for v in value], dtype=float)
        except ValueError as exc:
            raise self.fail(name, str(exc)) from None
        if np.any(np.abs(vector) > bound):
            raise self.fail(name, f"every value must be within ±{bound:g}, got {_shown(value)}")
        return vector

    def length_vector(self, name: str, sizes: tuple[int, ...], scale: float, default: Any = ...) -> np.ndarray:
        """A vector of lengths in metres (file unit × ``scale``), each within ±MAX_LENGTH_M."""
        return self.vector(name, sizes, default, bound=MAX_LENGTH_M / scale) * scale

    def length(self, name: str, scale: float, **checks: bool) -> float:
        """A length in metres (file unit × ``scale``), at most MAX_LENGTH_M."""
        return self.number(name, high=MAX_LENGTH_M / scale, **checks) * scale

    def table_list(self, name: str) -> list[dict]:
        value = self.get(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(name, "expected an array of tables ([[...]])")
        return value

    def sub(self, name: str, default: Any = ...) -> TableReader:
        value = self.get(name, default)
        if not isinstance(value, dict):
            raise self.fail(name, "expected a table")
        return TableReader(self.path, value, f"{self.prefix}{name}.", self.error)

    def item(self, name: str, index: int, table: dict) -> TableReader:
        return TableReader(self.path, table, f"{self.prefix}{name}[{index}].", self.error)


def parse_angle_or_number(value: Any) -> float:
    """A finite number, or a string ``[-][a*]pi[/b]`` such as ``"pi/6"`` or ``"-3*pi/4"`` (rad)."""
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {value!r}")
        return float(value)
    if isinstance(value, str):
        m = _ANGLE.match(value)
        if m:
            num = float(m["num"]) if m["num"] else 1.0
            den = float(m["den"]) if m["den"] else 1.0
            if den == 0 or not math.isfinite(num * math.pi / den):
                raise ValueError(f"angle {value!r} divides by zero or overflows")
            return (-1.0 if m["sign"] == "-" else 1.0) * num * math.pi / den
    raise ValueError(f"expected a number or an angle such as 'pi/6', got {_shown(value)}")
