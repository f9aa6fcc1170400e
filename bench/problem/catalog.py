"""The catalog: what a scene reference names, resolved in one place for every reader.

A reference is a built-in scene name (``paper-s1``, a file of ``robots/scenes/``), a path to a scene file, or
``FAMILY#i`` (instance i of a scene family: a family name of ``robots/families/`` or a family file, ``#``, an
instance number). :func:`read_any_scene` gives its validated :class:`SceneSpec`, :func:`load_problem` its
checked :class:`Problem`; :func:`catalog_names` lists what is built in. The scene reader (``scene``) and the
families (``families``) know nothing of each other's references: the families import the scene reader to parse
the scenes they draw, and only this module dispatches between the two.

May import: the rest of ``redbench.problem``, ``redbench.errors``.
"""

from __future__ import annotations

from pathlib import Path

from redbench.problem.families import family_names, instance_reference, instance_scene
from redbench.problem.instance_names import split_instance_name
from redbench.problem.problem import Problem, problem_from_spec
from redbench.problem.scene import SceneSpec, read_scene, scene_names


def read_any_scene(reference: str | Path) -> SceneSpec:
    """The validated scene of ``reference`` (a scene name or file, or ``FAMILY#i``)."""
    if split_instance_name(reference) is not None:
        return instance_scene(*instance_reference(reference))
    return read_scene(reference)


def load_problem(reference: str | Path) -> Problem:
    """Load and check a scene (by name such as ``paper-s1``, by path to a TOML file, or ``FAMILY#i``:
    instance i of a scene family)."""
    return problem_from_spec(read_any_scene(reference))


def catalog_names() -> dict[str, list[str]]:
    """The built-in scenes and scene families by name: ``{"scenes": [...], "families": [...]}``."""
    return {"scenes": scene_names(), "families": family_names()}
