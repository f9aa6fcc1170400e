"""The code version that keys results, and the environment stored with every run."""

from __future__ import annotations

import hashlib
import importlib.util
import os
import platform
import subprocess
from functools import cache
from importlib import metadata
from pathlib import Path

from redbench.arithmetic import arithmetic

# The packages whose source keys results, most specific first: in a checkout they are three
# folders (bench/, methods/, robots/), in a wheel robots/ and methods/ sit inside redbench/.
CODE_PACKAGES = ("redbench.robots", "redbench.methods", "redbench")
CODE_SUFFIXES = (".py", ".urdf")
LIBRARIES = ("redbench", "pin", "coal", "example-robot-data", "numpy", "scipy", "pandas", "qpsolvers", "osqp",
             "daqp", "quadprog", "dask", "distributed", "statsmodels", "toppra", "pin-pink", "drake", "mink", "mujoco")


def _package_dir(name: str) -> Path:
    return Path(importlib.util.find_spec(name).origin).resolve().parent


ROOT = _package_dir("redbench").parent  # the checkout (for git), or site-packages in a wheel install


@cache
def code_version() -> str:
    """sha256 (first 16 hex digits) of the suite's source (``*.py``, ``*.urdf`` of the packages
    ``redbench``, ``redbench.methods`` and ``redbench.robots``, and the built-in robots' published limits,
    ``robots/limits/*.toml``), each file named by its package and
    relative path so a checkout and a wheel of the same source agree: a change of code gives new
    cell keys, so stale results never mix."""
    digest = hashlib.sha256()
    seen: set[Path] = set()
    for package in CODE_PACKAGES:
        base = _package_dir(package)
        for path in sorted(base.rglob("*")):
            data = package == "redbench.robots" and path.suffix == ".toml" and path.parent.name == "limits"
            if (path.suffix in CODE_SUFFIXES or data) and "__pycache__" not in path.parts and path not in seen:
                seen.add(path)
                digest.update(f"{package}/{path.relative_to(base).as_posix()}".encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def blas_threads() -> list[dict]:
    """BLAS/OpenMP thread pools as threadpoolctl sees them."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return []
    return [{k: info.get(k) for k in ("internal_api", "num_threads", "version")} for info in threadpool_info()]


def environment() -> dict:
    """CPU, Python and library versions, BLAS threads, git commit and dirty flag, code version."""
    versions = {}
    for lib in LIBRARIES:
        try:
            versions[lib] = metadata.version(lib)
        except metadata.PackageNotFoundError:
            versions[lib] = None
    status = _git("status", "--porcelain", "--", ".", ":(exclude)results")  # results are outputs, not source
    return {
        "cpu": cpu_model(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "libraries": versions,
        "blas": blas_threads(),
        "arithmetic": arithmetic(),  # the BLAS kernel family asked for and run (redbench.arithmetic)
        "git_commit": _git("rev-parse", "HEAD"),
        "git_dirty": bool(status) if status is not None else None,
        "code_version": code_version(),
    }
