"""A robot's visual geometry (the meshes its model file draws it with), attached to the robot's own model.

The harness never reads it: distances use the collision model. The explorer's 3-D replay draws it.

The source is ``robot.visual_source`` (a URDF or MJCF), or the file the model came from. Its ``<visual>``
elements are loaded by Pinocchio (``buildGeomFromUrdf`` / ``buildGeomFromMJCF``, meshes read by coal's
assimp loader, scaled). Each one is attached to the frame of the same name in the robot's model. The source's
model may differ from the robot's: a reduced model with joints locked, joint placements snapped, a rail
added. A geometry at ``g.placement`` in the source's parent joint, on the source frame F (at ``F.placement``
in that joint), goes into the robot's frame F' of the same name at

    ``F'.placement · F.placement⁻¹ · g.placement``   (in the joint of F')

so it keeps its place on its link. A geometry whose frame the robot lacks is left out and counted.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin


@dataclass
class VisualModel:
    """The visual geometry on the robot's joints, the file it came from, and how many geometries of that
    file had no frame of the same name in the robot (left out)."""

    geometry: pin.GeometryModel
    source: str
    left_out: int


def visual_source_of(robot) -> str:
    """The file ``robot``'s visual geometry is read from: its ``visual_source``, else the file its model came
    from ("" where it names neither)."""
    return getattr(robot, "visual_source", "") or getattr(robot, "urdf_path", "")


def package_dirs(path: str | Path, extra: tuple[str, ...] = ()) -> list[str]:
    """Where ``package://NAME/...`` is looked for: ``extra``, then every folder above ``path``
    (example-robot-data's ``package://example-robot-data/robots/...`` resolves under its ``share``)."""
    return [*extra, *(str(p) for p in Path(path).resolve().parents)]


def _source_models(path: str, dirs: list[str]) -> tuple[pin.Model, pin.GeometryModel]:
    if path.endswith((".xml", ".mjcf")):
        model = pin.buildModelFromMJCF(path)
        return model, pin.buildGeomFromMJCF(model, path, pin.GeometryType.VISUAL)
    model = pin.buildModelFromUrdf(path)
    return model, pin.buildGeomFromUrdf(model, path, pin.GeometryType.VISUAL, package_dirs=dirs)


def visual_model(robot) -> VisualModel | None:
    """``robot``'s visual geometry on its own joints (module docstring), or None where it names no source
    file or the file draws nothing."""
    path = visual_source_of(robot)
    if not path or not Path(path).is_file():
        return None
    source_model, source_geometry = _source_models(str(path), package_dirs(path, getattr(robot, "package_dirs", ())))
    model = robot.model
    attached = pin.GeometryModel()
    left_out = 0
    for g in source_geometry.geometryObjects:
        frame = source_model.frames[g.parentFrame]
        if not model.existFrame(frame.name):
            left_out += 1
            continue
        target = model.getFrameId(frame.name)
        placement = model.frames[target].placement * frame.placement.inverse() * g.placement
        obj = pin.GeometryObject(g.name, model.frames[target].parentJoint, target, placement, g.geometry,
                                 g.meshPath, g.meshScale)
        obj.meshColor = g.meshColor
        attached.addGeometryObject(obj)
    if not attached.ngeoms:
        return None
    return VisualModel(attached, str(path), left_out)
