"""One arithmetic on every x86-64 machine (``redbench.arithmetic``), and committed results read from git."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.committed import committed_text

ROOT = Path(__file__).resolve().parent.parent
PROBE = ("import {first}; import numpy, scipy.linalg, os, json; from redbench.arithmetic import arithmetic; "
         "print(json.dumps([os.environ.get('OPENBLAS_CORETYPE'), arithmetic()]))")


def _run(first: str, **env) -> list:
    import json

    clean = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    out = subprocess.run([sys.executable, "-c", PROBE.format(first=first)], env={**clean, **env},
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_importing_redbench_fixes_the_kernel_family_before_numpy_loads():
    variable, record = _run("redbench")
    assert variable == "Haswell" and record["kernels"] == ["Haswell"] and record["fixed_family"]


def test_a_family_set_in_the_environment_is_kept_and_recorded_as_another():
    variable, record = _run("redbench", OPENBLAS_CORETYPE="Sandybridge")
    assert variable == "Sandybridge" and record["kernels"] == ["Sandybridge"] and not record["fixed_family"]


def test_numpy_loaded_first_is_not_changed_behind_its_back_but_recorded():
    variable, record = _run("numpy")  # OpenBLAS already chose by the CPU: too late to fix, so only recorded
    assert variable is None and record["openblas_coretype"] is None
    assert record["fixed_family"] == (record["kernels"] == ["Haswell"])


def test_every_run_records_its_arithmetic():
    from redbench.running.version import environment

    record = environment()["arithmetic"]
    assert set(record) == {"openblas_coretype", "kernels", "fixed_family"} and record["kernels"]


def test_the_committed_files_come_from_git_head_not_the_working_tree(tmp_path):
    """committed_text returns HEAD's blob even when the working tree's file was rewritten (as the main job does)."""
    git = lambda *a: subprocess.run(["git", *a], cwd=tmp_path, check=True, capture_output=True)  # noqa: E731
    git("init", "-q")
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "cells.csv").write_text("committed\n")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "c")
    (tmp_path / "results" / "cells.csv").write_text("rewritten by a main job\n")
    assert committed_text("results/cells.csv", repo=tmp_path) == "committed\n"
    with pytest.raises(AssertionError, match="cannot read"):
        committed_text("results/missing.csv", repo=tmp_path)


def test_no_test_reads_committed_results_from_the_working_tree():
    """Every test that reads results/ does it through tests.committed (git), never open() or read_csv() on the
    working tree's results/ folder."""
    offenders = []
    for path in sorted((ROOT / "tests").glob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            stripped = line.strip()
            if ('"results/' in stripped or "'results/" in stripped) and any(
                    call in stripped for call in ("open(", "read_csv(", "read_text(", "Path(")):
                offenders.append(f"{path.name}:{number}: {stripped}")
    assert not offenders, offenders
