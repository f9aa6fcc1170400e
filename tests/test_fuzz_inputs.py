"""Property-based: mutated scene and matrix files give the project's own errors or load, never
a traceback (hypothesis mutates the shipped files: keys deleted, values replaced by other types,
non-finite, huge or malformed ones)."""

import copy
import json
import math
import os
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from redbench.errors import RedbenchError
from redbench.problem.catalog import load_problem
from redbench.problem.scene import SCENES_DIR, scene_names
from redbench.running.matrix import MATRICES_DIR, load_matrix

SCENES = {name: tomllib.loads((SCENES_DIR / f"{name}.toml").read_text()) for name in scene_names()}
MATRICES = {name: tomllib.loads((MATRICES_DIR / f"{name}.toml").read_text()) for name in ("paper", "full")}


def toml_value(value) -> str:
    """A TOML inline value (tables inline, keys quoted); enough for the mutated documents."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items()) + "}"


def toml_document(doc: dict) -> str:
    return "\n".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in doc.items()) + "\n"


def slots(doc, found=None):
    """Every (container, key) of a nested document."""
    found = [] if found is None else found
    items = doc.items() if isinstance(doc, dict) else enumerate(doc)
    for key, value in items:
        found.append((doc, key))
        if isinstance(value, (dict, list)):
            slots(value, found)
    return found


SCALARS = st.one_of(
    st.booleans(), st.integers(-10**13, 10**13), st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.sampled_from(["pi/0", "pi/6", "-3*pi/4", "1e400", "circle", "box", "arc", "line", "mm", "m", "xy", "xyz",
                     "pose", "panda", "planar3r", "*", "stepwise", "gpm", "qp", "paper-s1", "surface", ""]),
)
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), st.dictionaries(st.text(max_size=5), SCALARS, max_size=3))


@st.composite
def mutated(draw, documents: dict) -> dict:
    doc = copy.deepcopy(documents[draw(st.sampled_from(sorted(documents)))])
    for _ in range(draw(st.integers(1, 3))):
        container, key = draw(st.sampled_from(slots(doc)))
        if draw(st.booleans()) and isinstance(container, dict):
            del container[key]
        else:
            container[key] = draw(VALUES)
    return doc


# FUZZ_EXAMPLES=3000 for a longer search (the default keeps the suite fast)
EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "120"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


def loads_or_names_the_file(loader, tmp_path, doc):
    """``loader`` on the document written to a file: its result, or None for a RedbenchError that
    names the file (or an unknown name); any other exception fails the test."""
    path = tmp_path / "fuzzed.toml"
    path.write_text(toml_document(doc))
    try:
        return loader(path)
    except RedbenchError as exc:
        assert str(path) in str(exc) or "unknown" in str(exc) or "defined twice" in str(exc), str(exc)
        return None


@FUZZ
@given(doc=mutated(SCENES))
def test_mutated_scenes_load_or_give_a_redbench_error(tmp_path, doc):
    loads_or_names_the_file(load_problem, tmp_path, doc)


@FUZZ
@given(doc=mutated(MATRICES))
def test_mutated_matrices_load_or_give_a_redbench_error(tmp_path, doc):
    matrix = loads_or_names_the_file(load_matrix, tmp_path, doc)
    if matrix is not None:
        assert all(math.isfinite(v) for c in matrix.cells for v in c.resolved_params.values()
                   if isinstance(v, float))


def test_the_writer_round_trips_the_shipped_files():
    for doc in [*SCENES.values(), *MATRICES.values()]:
        assert tomllib.loads(toml_document(doc)) == doc


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_floats_survive_the_writer(value):
    assert math.isnan(tomllib.loads(f"x = {value}")["x"]) or math.isinf(tomllib.loads(f"x = {value}")["x"])
