"""Scene-family files (``robots/families/*.toml``): their schema, as pydantic models.

A family describes distributions from which :mod:`families` draws scene instances; every length is
in the file's ``unit``, angles in rad, times in s. A range ``[lo, hi]`` is drawn uniformly (an
integer range uniformly over its integers); a single number is that number. Unknown keys, a
non-finite number, a range with ``lo > hi`` or a value out of its bounds are errors naming the file
and the dotted key (:class:`~redbench.errors.FamilyFileError`). ``family_json_schema()`` is the JSON
Schema of the format, for editors (``robots/families/family.schema.json``).

Pydantic rather than the scene files' hand-written reader: a family is nested distributions
(ranges, choices, per-joint lists) whose checks are declarative here, and the schema comes free.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from redbench.errors import FamilyFileError
from redbench.problem.table_reader import MAX_DURATION_S, MAX_FILE_BYTES, MAX_LENGTH_M, MAX_PARTS

Finite = Annotated[float, Field(allow_inf_nan=False)]
BOUND = MAX_LENGTH_M * 1000  # in the file's unit (mm at most): every length within ±100 m after conversion


def _range(value: float | list[float]) -> tuple[float, float]:
    return (float(value), float(value)) if not isinstance(value, list) else (float(value[0]), float(value[1]))


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


Range = Annotated[Finite | list[Finite], Field(description="a number, or [lo, hi] drawn uniformly")]


def _check_range(value, low: float = -BOUND, high: float = BOUND, name: str = "value"):
    if isinstance(value, list):
        if len(value) != 2:
            raise ValueError(f"a range is [lo, hi], got {len(value)} numbers")
        if value[0] > value[1]:
            raise ValueError(f"lo > hi in {value}")
    lo, hi = _range(value)
    if lo < low or hi > high:
        raise ValueError(f"{name} must lie in [{low:g}, {high:g}], got {value}")
    return value


class StartSpec(_Strict):
    """The path's start and q0: either ``box`` (a start point drawn uniformly in it, q0 from the robot's
    analytic manifold on ``branch`` with θs uniform over the start's feasible interval) or ``q0`` (q0
    drawn per joint, the start at its forward kinematics)."""

    box: list[Range] | None = Field(None, description="per world axis (x, y[, z]) a range, file units")
    branch: int | Literal["random"] = Field("random", description="manifold branch of q0, or random")
    q0: list[Range] | None = Field(None, description="per joint a range (rad or m), clipped to the limits")

    @model_validator(mode="after")
    def _one_mode(self):
        if (self.box is None) == (self.q0 is None):
            raise ValueError("give exactly one of box (q0 by inverse kinematics) or q0 (joint ranges)")
        for axis in self.box or []:
            _check_range(axis)
        for joint in self.q0 or []:
            _check_range(joint, -100.0, 100.0, "a joint range")
        if self.box is not None and len(self.box) not in (2, 3):
            raise ValueError(f"box has a range per axis (2 or 3), got {len(self.box)}")
        return self


class PathFamily(_Strict):
    duration: Range = Field(2.0, description="s")
    parts: int | list[int] = Field(20, description="an integer or [lo, hi]")
    segments: int | list[int] = Field(1, description="number of segments, an integer or [lo, hi]")
    kinds: list[Literal["line", "arc"]] = Field(["line", "arc"], min_length=1)
    line_length: Range | None = Field(None, description="file units (beside-path layout)")
    arc_radius: Range | None = Field(None, description="file units (beside-path layout)")
    arc_angle: Range | None = Field(None, description="rad, magnitude; the sign is drawn (beside-path layout)")
    plane_normal: list[Finite] | None = Field(None, description="arcs in this plane (default: z for planar "
                                                                    "robots, a random plane otherwise)")

    @field_validator("duration")
    @classmethod
    def _duration(cls, v):
        return _check_range(v, 1e-3, MAX_DURATION_S, "duration")

    @field_validator("parts", "segments")
    @classmethod
    def _counts(cls, v, info):
        return _check_range(v, 1, MAX_PARTS if info.field_name == "parts" else 100, info.field_name)

    @field_validator("line_length", "arc_radius")
    @classmethod
    def _lengths(cls, v, info):
        return v if v is None else _check_range(v, 0.0, BOUND, info.field_name)

    @field_validator("arc_angle")
    @classmethod
    def _angle(cls, v):
        return v if v is None else _check_range(v, 0.0, 6.3, "arc_angle")


class ObstacleFamily(_Strict):
    """Obstacles beside the path: each at a fraction ``at`` of the path's length, moved off it along a
    direction perpendicular to the path (a side drawn at random) so that its surface is ``gap`` from
    the path point."""

    count: int | list[int] = 1
    shape: Literal["circle", "sphere"] = "circle"
    radius: Range = Field(..., description="file units")
    at: Range = Field([0.2, 0.8], description="fraction of the path length")
    gap: Range = Field(..., description="file units, from the path point to the obstacle's surface")
    margin: Finite = Field(..., gt=0, description="validity: every path point at least this far from every "
                                                  "obstacle's surface (file units)")

    @field_validator("count")
    @classmethod
    def _count(cls, v):
        return _check_range(v, 1, 100, "count")

    @field_validator("radius", "gap")
    @classmethod
    def _positive(cls, v, info):
        return _check_range(v, 0.0, BOUND, info.field_name)

    @field_validator("at")
    @classmethod
    def _fraction(cls, v):
        return _check_range(v, 0.0, 1.0, "at")


class WindowFamily(_Strict):
    """The paper's §4 window task with drawn geometry (planar, file units): a wall whose outer face is at
    x = ``face`` and ``thickness`` thick, an opening from ``sill`` to ``sill + opening`` high; the corners
    A, B, C, D of the opening are the criterion's points, the wall above and below it boxes (collision
    only). The path: from the start, an arc of ``arc_radius`` about the point that far below it, a
    quarter turn clockwise (into the wall), then a line ``drop`` down; every path point at least
    ``margin`` from the wall."""

    face: Range = 0.0
    thickness: Range
    sill: Range
    opening: Range
    arc_radius: Range
    drop: Range
    margin: Finite = Field(..., gt=0)

    @field_validator("face", "thickness", "sill", "opening", "arc_radius", "drop")
    @classmethod
    def _lengths(cls, v, info):
        return _check_range(v, -BOUND if info.field_name == "face" else 0.0, BOUND, info.field_name)


class CriterionFamily(_Strict):
    k_p: Finite = Field(..., ge=0, le=1e12, description="per unit²")
    lambda_over_radius: Range | None = Field(None, description="λ = this × the first obstacle's radius")
    lambda_: Range | None = Field(None, alias="lambda", description="λ itself (file units), instead")
    dmin: Literal["centre", "surface"] = "centre"
    links: list[str] | None = Field(None, description="the robot geometries in d_min (default all)")

    @field_validator("lambda_over_radius")
    @classmethod
    def _factor(cls, v):
        return v if v is None else _check_range(v, 1e-3, 1000.0, "lambda_over_radius")

    @field_validator("lambda_")
    @classmethod
    def _lambda(cls, v):
        return v if v is None else _check_range(v, 0.0, BOUND, "lambda")

    @model_validator(mode="after")
    def _one_lambda(self):
        if (self.lambda_over_radius is None) == (self.lambda_ is None):
            raise ValueError("give exactly one of lambda_over_radius and lambda")
        return self


class FamilyFile(_Strict):
    """A scene family: see the module docstring."""

    name: str = Field(..., pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    robot: str
    task_space: Literal["xy", "xyz", "pose"]
    unit: Literal["m", "mm", "cm"] = "m"
    seed: int = Field(..., ge=0, lt=2**63)
    max_rejected_share: Finite = Field(0.9, gt=0, lt=1, description="a family whose draws are rejected more "
                                                                     "often than this is an error")
    start: StartSpec
    path: PathFamily
    obstacles: ObstacleFamily | None = Field(None, description="obstacles beside a drawn path (this layout) ...")
    window: WindowFamily | None = Field(None, description="... or the window task's wall and path (that one)")
    criterion: CriterionFamily
    methods: dict[str, dict[str, Finite | int | str | bool]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _one_layout(self):
        if (self.obstacles is None) == (self.window is None):
            raise ValueError("give exactly one of [obstacles] (obstacles beside a drawn path) and [window]")
        if self.obstacles is not None:
            missing = [k for k in ("line_length", "arc_radius", "arc_angle") if getattr(self.path, k) is None]
            if missing:
                raise ValueError(f"path.{missing[0]} is needed with [obstacles]")
            if self.criterion.lambda_over_radius is None:
                raise ValueError("criterion.lambda_over_radius is needed with [obstacles]")
        return self


def family_json_schema() -> dict:
    """The JSON Schema of a family file."""
    return FamilyFile.model_json_schema()


def _keys_at(loc: tuple) -> list[str]:
    """The keys a family file allows in the table at ``loc`` (for an unknown-key error)."""
    model: type[BaseModel] = FamilyFile
    for part in loc:
        annotation = model.model_fields[str(part)].annotation if str(part) in model.model_fields else None
        nested = [a for a in getattr(annotation, "__args__", (annotation,)) if isinstance(a, type)
                  and issubclass(a, BaseModel)]
        if not nested:
            return []
        model = nested[0]
    return sorted(field.alias or name for name, field in model.model_fields.items())


def read_family(path: Path) -> tuple[FamilyFile, bytes]:
    """Read and validate a family file; a bad key raises one :class:`FamilyFileError` naming it."""
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise FamilyFileError(path, None, f"larger than {MAX_FILE_BYTES} bytes")
        content = path.read_bytes()
        raw = tomllib.loads(content.decode("utf-8"))
    except OSError as exc:
        raise FamilyFileError(path, None, f"cannot be read: {exc.strerror or exc}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise FamilyFileError(path, None, f"not valid TOML: {exc}") from None
    try:
        return FamilyFile.model_validate(raw), content
    except ValidationError as exc:
        errors = exc.errors()
        # a misspelt key also makes the right one missing: name the unknown key, not the missing one
        error = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        key = ".".join(str(part) for part in error["loc"] if not str(part).startswith(("function-", "list[")))
        message = error["msg"].removeprefix("Value error, ")
        if error["type"] == "extra_forbidden":
            valid = _keys_at(error["loc"][:-1])
            close = difflib.get_close_matches(str(error["loc"][-1]), valid, n=1)
            message = (f"unknown key{f' (did you mean {close[0]!r}?)' if close else ''}; valid keys: "
                       f"{', '.join(valid)}")
        raise FamilyFileError(path, key or None, message) from None
