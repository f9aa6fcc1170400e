"""The exceptions of redbench: one root, subclasses that carry what went wrong.

Every message names the file, the key or the name that was wrong and, where there is a
closed set, the valid options, so a user can fix the input without reading the code.
"""

from __future__ import annotations

from collections.abc import Iterable


class RedbenchError(Exception):
    """Root of every error redbench raises on purpose."""


class UnknownNameError(RedbenchError, KeyError):
    """A name (robot, scene, method, solver, ...) that is not registered.

    Attributes:
        kind: what was looked up, e.g. ``"robot"``.
        name: the name given.
        known: the valid names.
    """

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        self.kind = kind
        self.name = name
        self.known = sorted(known)
        super().__init__(f"unknown {kind} {name!r}; known: {', '.join(self.known) or '(none)'}")

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return str(self.args[0])


class InputFileError(RedbenchError):
    """An input file (scene or matrix) that cannot be read, or a key in it that is missing
    or malformed.

    Attributes:
        path: the file.
        key: the dotted key at fault (``"obstacles[0].radius"``), or ``None``.
    """

    def __init__(self, path: object, key: str | None, problem: str):
        self.path = str(path)
        self.key = key
        where = f"{self.path}: key {key!r}" if key else self.path
        super().__init__(f"{where}: {problem}")


class SceneFileError(InputFileError):
    """A scene file that cannot be read, or a key in it that is missing or malformed."""


class FamilyFileError(InputFileError):
    """A scene-family file that cannot be read, a key in it that is missing or malformed, or a family
    whose draws are mostly rejected."""


class MatrixFileError(InputFileError):
    """A matrix file that cannot be read, or a key in it that is missing or malformed."""


class InfeasibleProblemError(RedbenchError):
    """A scene that is well formed but cannot be run: q0 outside the joint limits,
    a path out of reach, an obstacle overlapping the robot at q0."""


class ParameterError(RedbenchError, ValueError):
    """A method parameter with a wrong name, type or range."""


class MethodFailure(RedbenchError):
    """A method could not produce a configuration for a step (reported as a failed cell)."""


class RobotFileError(InputFileError):
    """A robot data file (its joint limits, ``robots/limits/``) that cannot be read, or a key in it that is
    missing or malformed."""


class OutputError(RedbenchError):
    """An output (a report, a site, an export, a store) that cannot be written: the disk is full, the folder
    read-only, or no permission."""

