"""The committed results, read from git (HEAD's blobs, never the working tree: ``bash scripts/main`` rewrites
``results/`` and a test reading the working tree would then compare the fresh files with themselves), and the
comparison of a fresh export with them.

The comparison (``assert_same_non_timing``), per cell:

* a cell the committed export marks knife-edge (its perturbation probe flipped an outcome,
  ``redbench.running.robustness``): only its identity is compared;
* every other cell: its outcomes exactly (status, collision count, executable as timed, message);
* a cell whose probe trajectory stayed within ``DIVERGED_DQ`` (it did not take another way): every float
  column too, at ``FLOAT_RTOL`` / ``FLOAT_ATOL`` under the suite's fixed kernel family and at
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
from redbench.running.robustness import DIVERGED_DQ

ROOT = Path(__file__).resolve().parent.parent
OUTCOME_COLUMNS = ("status", "collisions", "executable_as_timed", "message")
PROBE_COLUMNS = ("knife_edge", "knife_edge_flips", "probe_max_dq")  # the probe's own record: not an outcome
FLOAT_RTOL, FLOAT_ATOL = 1e-9, 1e-15  # the fixed family: the same bits, up to a tracking error's 1e-16 rounding
# the largest differences measured between kernel families on the cells the tests rerun (relative, absolute)
MEASURED = {"rtol": 1e-7, "atol": 1e-11}
OTHER_FAMILY_RTOL, OTHER_FAMILY_ATOL = 1e-6, 1e-10


def committed_text(relative: str, repo: Path = ROOT) -> str:
    """The file at ``relative`` (to the checkout) as HEAD holds it."""
    out = subprocess.run(["git", "show", f"HEAD:{relative}"], cwd=repo, capture_output=True, text=True)
    if out.returncode != 0:
        raise AssertionError(f"cannot read {relative} from git HEAD in {repo}: {out.stderr.strip()}")
    return out.stdout


def committed_csv(relative: str, repo: Path = ROOT, **read_csv) -> pd.DataFrame:
    """A committed CSV (``results/<matrix>/cells.csv``) as HEAD holds it."""
    return pd.read_csv(io.StringIO(committed_text(relative, repo)), **read_csv)


def _knife_edge(frame: pd.DataFrame) -> np.ndarray:
    return frame["knife_edge"].astype(str).str.lower().eq("true").to_numpy() if "knife_edge" in frame else \
        np.zeros(len(frame), bool)


def _stable(frame: pd.DataFrame) -> np.ndarray:
    dq = pd.to_numeric(frame.get("probe_max_dq", pd.Series(np.nan, index=frame.index)), errors="coerce")
    return ~(dq > DIVERGED_DQ).to_numpy()


def assert_same_non_timing(fresh: pd.DataFrame, committed: pd.DataFrame) -> None:
    """Every column but the step times and the probe's own record compared as the module docstring says."""
    assert len(fresh) == len(committed)
    ids = ["scene", "method", "params", "repeat"]
    assert fresh[ids].astype(str).values.tolist() == committed[ids].astype(str).values.tolist()
    robust = ~_knife_edge(committed)
    stable = robust & _stable(committed)
    fixed = arithmetic()["fixed_family"]
    rtol, atol = (FLOAT_RTOL, FLOAT_ATOL) if fixed else (OTHER_FAMILY_RTOL, OTHER_FAMILY_ATOL)
    for column in committed.columns:
        if column in TIMING_COLUMNS or column in ("timed_on", *PROBE_COLUMNS) or column in ids:
            continue
        rows = robust if column in OUTCOME_COLUMNS or committed[column].dtype.kind not in "fi" else stable
        a, b = fresh.loc[rows, column], committed.loc[rows, column]
        if committed[column].dtype.kind in "fi" and column not in OUTCOME_COLUMNS:
            np.testing.assert_allclose(a.astype(float), b.astype(float), rtol=rtol, atol=atol,
                                       err_msg=f"{column} ({'fixed' if fixed else 'another'} kernel family)")
        else:
            got, want = a.astype(str).replace("nan", "").tolist(), b.astype(str).replace("nan", "").tolist()
            wrong = [(committed.scene[i], committed.method[i], x, y)
                     for i, x, y in zip(committed.index[rows], got, want) if x != y]
            assert not wrong, f"{column}: {len(wrong)} robust cell(s) differ: {wrong[:5]}"
