import shutil

import pytest

from redbench.errors import MatrixFileError
from redbench.problem.scene import SCENES_DIR
from redbench.running.matrix import cell_key, load_matrix


def write_matrix(tmp_path, text, name="m.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


GRID = """
name = "grid"
repeats = 2
[[groups]]
scenes = ["paper-s1", "paper-s2"]
methods = ["stepwise", "gpm-adaptive"]
[groups.params.stepwise]
k = [0.001, 0.002, 0.003]
rule = ["eq2", "eq3"]
[groups.params.gpm-adaptive]
psi = [-1.0, -0.5]
[filters]
exclude = ["paper-s2/gpm-adaptive*psi=-0.5*"]
"""


def test_expansion_is_a_cartesian_product_with_repeats_and_filters(tmp_path):
    matrix = load_matrix(write_matrix(tmp_path, GRID))
    # per scene: stepwise 3×2 + gpm-adaptive 2, times 2 repeats; minus the 2 excluded cells
    assert len(matrix.cells) == 2 * (6 + 2) * 2 - 2
    assert len({c.key for c in matrix.cells}) == len(matrix.cells)
    ids = [c.id for c in matrix.cells]
    assert "paper-s1/stepwise[k=0.001,rule=eq2]#1" in ids
    assert not any(i.startswith("paper-s2/gpm-adaptive[psi=-0.5]") for i in ids)
    only = load_matrix(write_matrix(tmp_path, GRID), only="paper-s1/gpm*")
    assert {c.id for c in only.cells} == {f"paper-s1/gpm-adaptive[psi={p}]#{r}" for p in (-1.0, -0.5) for r in (0, 1)}


def test_keys_change_with_scene_content_method_params_repeat_and_code_version(tmp_path):
    base = cell_key(b"scene", "gpm", {"k": 1.0}, 0, "v1")
    assert base == cell_key(b"scene", "gpm", {"k": 1.0}, 0, "v1")
    for other in (cell_key(b"scene2", "gpm", {"k": 1.0}, 0, "v1"), cell_key(b"scene", "qp", {"k": 1.0}, 0, "v1"),
                  cell_key(b"scene", "gpm", {"k": 2.0}, 0, "v1"), cell_key(b"scene", "gpm", {"k": 1.0}, 1, "v1"),
                  cell_key(b"scene", "gpm", {"k": 1.0}, 0, "v2")):
        assert other != base
    # the same scene given by path with different content gives a different key
    copy = tmp_path / "paper-s1.toml"
    shutil.copy(SCENES_DIR / "paper-s1.toml", copy)
    text = f'[[groups]]\nscenes = ["{copy}"]\nmethods = ["gpm"]\n'
    before = load_matrix(write_matrix(tmp_path, text)).cells[0].key
    copy.write_text(copy.read_text().replace("parts = 10", "parts = 11"))
    assert load_matrix(write_matrix(tmp_path, text)).cells[0].key != before


def test_shipped_matrices_expand():
    paper = load_matrix("paper")
    assert {c.scene for c in paper.cells} == {"paper-s1", "paper-s2", "paper-s2-lambda40", "paper-gpm",
                                              "paper-timing", "window"}
    periods = {c.params.get("period") for c in paper.cells if c.scene == "paper-gpm"}
    assert periods == {0.01, 0.005, 0.001}
    full = load_matrix("full")
    assert {c.repeat for c in full.cells} == set(range(5))
    assert paper.margins == {"min_clearance_m": 1e-3}  # the declared default (metrics.PRACTICAL_MARGINS)


@pytest.mark.parametrize("text, key, fragment", [
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["nope"]\n', "groups[0].methods", "unknown method 'nope'; known:"),
    ('[[groups]]\nscenes = ["nope"]\nmethods = ["gpm"]\n', "groups[0].scenes", "unknown scene 'nope'; known:"),
    ('repeats = 0\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "repeats", "integer in [1, 1000]"),
    ('repeats = 100000\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "repeats", "integer in [1, 1000]"),
    ('[[groups]]\nscenes = "paper-s1"\nmethods = ["gpm"]\n', "groups[0].scenes", "list of strings"),
    ('groups = [1]\n', "groups", "array of tables"),
    ('[filters]\nexclude = 5\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "filters.exclude",
     "list of strings"),
    ('[filters]\nexlude = ["x"]\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "filters.exlude",
     "unknown key; valid keys: exclude"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\nparams = 5\n', "groups[0].params", "expected a table"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n[groups.params.gpm]\nk = [0.1, nan]\n',
     "groups[0].params.gpm", "must be finite"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n[groups.params.gpm]\nkk = 1.0\n',
     "groups[0].params.gpm", "unknown parameter 'kk'; valid: k, feedback, period"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm-adaptive"]\n[groups.params.gpm-adaptive]\npsi = -3.0\n',
     "groups[0].params.gpm-adaptive", "outside [-1.0, -0.2]"),
    ('name = "../../etc"\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "name", "not a plain name"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n[groups.params.gpm]\nk = ' + str(list(range(400)))
     + '\nfeedback = ' + str([float(i) for i in range(300)]) + '\n', "groups[0].params.gpm",
     "the grid expands to 120000 parameter sets"),
    ('repeats = 1000\n[[groups]]\nscenes = ["*"]\nmethods = ["*"]\n[groups.params.gpm]\nk = ' + str(list(range(50)))
     + '\n', "groups[0]", "cells (with repeats) by this group; at most 100000"),
    ('[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n[groups.params.qp]\nsolver = ["daqp"]\n',
     "groups[0].params.qp", "not in this group's methods"),
    ('[[groups]]\nscene = ["paper-s1"]\n', "groups[0].scene", "unknown key"),
    ('[margins]\nclearance = 0.001\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n', "margins.clearance",
     "unknown key; valid keys: min_clearance_m"),
    ('[margins]\nmin_clearance_m = -0.001\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n',
     "margins.min_clearance_m", "expected a number in [0, 0.1] (m)"),
    ('[margins]\nmin_clearance_m = "1 mm"\n[[groups]]\nscenes = ["paper-s1"]\nmethods = ["gpm"]\n',
     "margins.min_clearance_m", "expected a number"),
])
def test_bad_matrix_names_file_and_key(tmp_path, text, key, fragment):
    path = write_matrix(tmp_path, text)
    with pytest.raises(MatrixFileError) as err:
        load_matrix(path)
    assert err.value.key == key and fragment in str(err.value) and str(path) in str(err.value)
