"""The committed results, read from git (HEAD's blobs, never the working tree: ``bash scripts/main`` rewrites
``results/`` and a test reading the working tree would then compare the fresh files with themselves), and the
comparison of a fresh export with them.

The comparison (``assert_same_non_timing``), per cell:

* a cell the committed export marks knife-edge (its perturbation probe flipped an outcome,
  ``redbench.running.robustness``) or diverged (the probe's trajectory moved by more than ``DIVERGED_DQ``: it took
  another way): only its identity is compared (every cell whose outcome changed between two kernel families
  in the families run was one of these);
* every robust cell (neither): its outcomes exactly (status, collision count, executable as timed, message),
  and every float column, at ``FLOAT_RTOL`` / ``FLOAT_ATOL`` under the suite's fixed kernel family and at
  ``OTHER_FAMILY_RTOL`` / ``OTHER_FAMILY_ATOL`` under another one. Measured on the committed cells rerun under
  Sandybridge and SkylakeX kernels against Haswell's: see ``MEASURED`` below; the tolerances are ten times
  that or more.
"""

from __future__ import annotations

import io
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

from redbench.arithmetic import arithmetic
from redbench.running.metrics import TIMING_COLUMNS
from redbench.running.robustness import probe_flags

ROOT = Path(__file__).resolve().parent.parent
OUTCOME_COLUMNS = ("status", "collisions", "executable_as_timed", "message")
PROBE_COLUMNS = ("knife_edge", "knife_edge_flips", "probe_max_dq")  # the probe's own record: not an outcome
FLOAT_RTOL, FLOAT_ATOL = 1e-9, 1e-15  # the fixed family: the same bits, up to a tracking error's 1e-16 rounding
# the largest differences measured between kernel families: every paper and spatial cell run under Sandybridge and
# SkylakeX kernels against the committed Haswell ones (no outcome differed, no cell was knife-edge). Every float
# column but the step times agreed within atol 1.7e-10 (max_orientation_error_rad of a peer's 1e-6 rad error,
# Sandybridge) plus rtol 8.3e-7 (acceleration_limit_ratio, velocity_fluctuation); min_clearance_m within 1.0e-9 m
MEASURED = {"rtol": 8.3e-7, "atol": 1.7e-10}
OTHER_FAMILY_RTOL, OTHER_FAMILY_ATOL = 1e-5, 2e-9  # twelve times the measured spread


def committed_text(relative: str, repo: Path = ROOT) -> str:
    """The file at ``relative`` (to the checkout) as HEAD holds it."""
    out = subprocess.run(["git", "show", f"HEAD:{relative}"], cwd=repo, capture_output=True, text=True)
    if out.returncode != 0:
        raise AssertionError(f"cannot read {relative} from git HEAD in {repo}: {out.stderr.strip()}")
    return out.stdout


def committed_csv(relative: str, repo: Path = ROOT, **read_csv) -> pd.DataFrame:
    """A committed CSV (``results/<matrix>/cells.csv``) as HEAD holds it."""
    return pd.read_csv(io.StringIO(committed_text(relative, repo)), **read_csv)


def robust_rows(frame: pd.DataFrame) -> np.ndarray:
    """Per row of an export, whether the cell is robust (``running.robustness.robust``); an export without the
    probe's columns (written before it) has every cell robust."""
    if "knife_edge" not in frame:
        return np.ones(len(frame), bool)
    knife, moved = probe_flags(frame["knife_edge"], pd.to_numeric(frame["probe_max_dq"], errors="coerce"))
    return ~(knife | moved)


def _text(column: pd.Series) -> list[str]:
    """A column as text, a missing value as '' (pandas keeps NaN through astype(str) for its string dtype), a
    number as its float (a count read as 0 in one export and 0.0 in another is the same count)."""
    return ["" if pd.isna(v) else repr(float(v)) if isinstance(v, (int, float, np.number)) else str(v)
            for v in column.tolist()]


def assert_same_non_timing(fresh: pd.DataFrame, committed: pd.DataFrame) -> None:
    """Every column but the step times and the probe's own record compared as the module docstring says."""
    assert len(fresh) == len(committed)
    ids = ["scene", "method", "params", "repeat"]
    assert fresh[ids].astype(str).values.tolist() == committed[ids].astype(str).values.tolist()
    robust = robust_rows(committed)
    fixed = arithmetic()["fixed_family"]
    rtol, atol = (FLOAT_RTOL, FLOAT_ATOL) if fixed else (OTHER_FAMILY_RTOL, OTHER_FAMILY_ATOL)
    for column in committed.columns:
        if column in TIMING_COLUMNS or column in ("timed_on", *PROBE_COLUMNS) or column in ids:
            continue
        rows = robust
        a, b = fresh.loc[rows, column], committed.loc[rows, column]
        if committed[column].dtype.kind in "fi" and column not in OUTCOME_COLUMNS:
            np.testing.assert_allclose(a.astype(float), b.astype(float), rtol=rtol, atol=atol,
                                       err_msg=f"{column} ({'fixed' if fixed else 'another'} kernel family)")
        else:
            got, want = _text(a), _text(b)
            wrong = [(committed.scene[i], committed.method[i], x, y)
                     for i, x, y in zip(committed.index[rows], got, want) if x != y]
            assert not wrong, f"{column}: {len(wrong)} robust cell(s) differ: {wrong[:5]}"
