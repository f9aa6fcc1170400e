"""A scene's ``[robot]`` table: a robot from outside the suite, read into a
:class:`~redbench.robots.inline.RobotSource` (the keys below; file paths relative to the scene file).

```toml
[robot]
name = "xarm7"                      # its name in results (default: the file's stem or the erd name)
erd = "xarm7"                       # exactly one of: an example-robot-data name,
# urdf = "arm.urdf"                 #   a URDF file (package_dirs: where package:// meshes are; default its folder)
# mjcf = "arm.xml"                  #   an MJCF file
task_frame = "link_eef"             # the frame whose origin (or pose) is the task
task_spaces = ["xyz", "pose"]       # default ["xyz"]
self_motion = { xyz = ["joint3", "joint5", "joint6", "joint7"] }   # per task space, joint names
locked = { joint8 = 0.0 }           # joints fixed at a value (rad or m); default none
capsule_margin = 0.002              # m, added to every capsule fitted to a collision mesh (default 2 mm)
```
"""

from __future__ import annotations

from pathlib import Path

from redbench.problem.table_reader import TableReader
from redbench.robots.inline import DEFAULT_CAPSULE_MARGIN_M, RobotSource

ROBOT_KEYS = {"name", "erd", "urdf", "mjcf", "package_dirs", "task_frame", "task_spaces", "self_motion", "locked",
              "capsule_margin"}
TASK_SPACES = ("xy", "xyz", "pose")


def read_robot_table(reader: TableReader, scene_path: Path) -> RobotSource:
    """The ``[robot]`` table of a scene (module docstring); every malformed key raises naming the file and key."""
    reader.check_keys(ROBOT_KEYS)
    given = [k for k in ("erd", "urdf", "mjcf") if reader.has(k)]
    if len(given) != 1:
        raise reader.fail(given[1] if len(given) > 1 else None,
                          "give exactly one of erd (an example-robot-data name), urdf or mjcf (a file)")
    kind = given[0]
    folder = Path(scene_path).parent
    files = {}
    if kind in ("urdf", "mjcf"):
        path = Path(reader.string(kind))
        path = path if path.is_absolute() else folder / path
        if path.is_dir():
            raise reader.fail(kind, f"{path} is a folder; name the {kind.upper()} file in it")
        if not path.is_file():
            raise reader.fail(kind, f"no such file: {path}")
        files[kind] = path.resolve()
    else:
        files["erd"] = reader.string("erd")
    spaces = tuple(reader.strings("task_spaces", ["xyz"]))
    for space in spaces:
        if space not in TASK_SPACES:
            raise reader.fail("task_spaces", f"unknown task space {space!r}; valid: {', '.join(TASK_SPACES)}")
    motion = reader.sub("self_motion", {})
    motion.check_keys(set(spaces))
    # an empty list: the task leaves no joint free (no self-motion; methods that need one skip the scene)
    self_motion = {space: tuple(motion.strings(space, nonempty=False)) for space in motion.table}
    locked_table = reader.sub("locked", {})
    locked = {name: locked_table.number(name) for name in locked_table.table}
    dirs = tuple((p if p.is_absolute() else folder / p).resolve()
                 for p in map(Path, reader.strings("package_dirs", [], nonempty=False)))
    default_name = files["erd"] if kind == "erd" else files[kind].stem
    return RobotSource(name=reader.string("name", default_name), task_frame=reader.string("task_frame"),
                       task_spaces=spaces, self_motion=self_motion, locked=locked,
                       capsule_margin=reader.number("capsule_margin", DEFAULT_CAPSULE_MARGIN_M, nonnegative=True),
                       package_dirs=dirs, **files)
