"""The report's figures (matplotlib, PNG), redrawn from stored series only.

Robot poses are drawn by forward kinematics of the stored q (the harness's Pinocchio model);
no method is run.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from redbench.errors import RedbenchError  # noqa: E402
from redbench.problem.catalog import load_problem  # noqa: E402
from redbench.reporting.drawing import draw_obstacles  # noqa: E402
from redbench.reporting.drawing import three_views as drawing_three_views  # noqa: E402
from redbench.reporting.results_view import ResultsView  # noqa: E402
from redbench.running.metrics import joint_velocities, tracking_errors  # noqa: E402

DPI = 100


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _stepwise_series(view: ResultsView, scene: str):
    """The series of the scene's default stepwise cell, or None if it is missing or not ok."""
    cell = view.ok_cell(scene, "stepwise")
    return None if cell is None else view.series(cell.key)


def configurations(view: ResultsView, scene: str, out: Path, title: str) -> Path | None:
    """Links drawn at every sample with the obstacle (Figs 6, 9, 14)."""
    series = _stepwise_series(view, scene)
    if series is None:
        return None
    problem = load_problem(scene)
    scale, unit = problem.scene.scale, problem.scene.unit
    fig, ax = plt.subplots(figsize=(6, 6))
    draw_obstacles(ax, problem.scene.obstacles, scale)
    cmap = plt.get_cmap("viridis")
    n = len(series.q)
    for k, q in enumerate(series.q):
        pts = problem.robot.draw_points(q) / scale
        ax.plot(pts[:, 0], pts[:, 1], "-o", color=cmap(k / max(1, n - 1)), lw=1, ms=2)
    ax.plot(series.target[:, 0] / scale, series.target[:, 1] / scale, "k--", lw=1, label="path")
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.set_title(title)
    ax.legend(loc="best")
    return _save(fig, out)


def is_spatial(scene: str) -> bool:
    """True for a built-in or loadable scene whose robot is not planar (False if it cannot be loaded)."""
    try:
        return not load_problem(scene).robot.planar
    except RedbenchError:
        return False


SPATIAL_POSES = 12  # arm poses drawn per spatial scene, evenly spaced over the samples


def three_views(view: ResultsView, scene: str, out: Path, title: str) -> Path | None:
    """A spatial scene in three orthogonal projections: obstacles, the path, and the stepwise arm
    (the ``draw_frames`` polyline by forward kinematics of the stored q) at evenly spaced samples."""
    series = _stepwise_series(view, scene)
    if series is None:
        return None
    problem = load_problem(scene)
    scale, unit = problem.scene.scale, problem.scene.unit
    cmap = plt.get_cmap("viridis")
    n = len(series.q)
    shown = np.unique(np.linspace(0, n - 1, SPATIAL_POSES).round().astype(int))
    poses = [problem.robot.draw_points(series.q[k]) / scale for k in shown]

    def draw(ax, i, j):
        draw_obstacles(ax, problem.scene.obstacles, scale, axes=(i, j))
        for k, pts in zip(shown, poses):
            ax.plot(pts[:, i], pts[:, j], "-o", color=cmap(k / max(1, n - 1)), lw=1.2, ms=2)
        ax.plot(series.target[:, i] / scale, series.target[:, j] / scale, "k--", lw=1, label="path")

    fig, axes = drawing_three_views(unit, draw)
    axes[0].legend(loc="best")
    fig.suptitle(title)
    return _save(fig, out)


def joint_angles(view: ResultsView, scene: str, out: Path) -> Path | None:
    """Joint angles over time (Fig. 7)."""
    s = _stepwise_series(view, scene)
    if s is None:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for j in range(s.q.shape[1]):
        ax.plot(s.t, np.degrees(s.q[:, j]), "-o", ms=3, label=f"θ{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title(f"{scene}, stepwise: joint angles (Fig. 7)")
    ax.legend()
    ax.grid(alpha=0.3)
    return _save(fig, out)


def dmin_and_h(view: ResultsView, scene: str, out: Path) -> Path | None:
    """d_min and H_v over time (Fig. 8)."""
    s = _stepwise_series(view, scene)
    if s is None:
        return None
    problem = load_problem(scene)
    scale, unit = problem.scene.scale, problem.scene.unit
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(s.t, s.d_min / scale, "b-o", ms=3, label="d_min")
    radius = max((o.radius for o in problem.scene.obstacles), default=0.0) / scale
    ax.axhline(radius, color="tab:red", ls=":", label="obstacle radius")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"d_min [{unit}]")
    ax2 = ax.twinx()
    ax2.plot(s.t, s.h, "g-s", ms=3, label="H_v")
    ax2.set_ylabel("H_v")
    lines = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    ax.legend(lines, ["d_min", "obstacle radius", "H_v"], loc="best")
    ax.set_title(f"{scene}, stepwise: d_min and H_v (Fig. 8)")
    return _save(fig, out)


def velocities_side_by_side(view: ResultsView, scenes: tuple[str, str], out: Path) -> Path | None:
    """Joint velocities at λ = 45 and λ = 40 (Figs 10, 11)."""
    series = [_stepwise_series(view, s) for s in scenes]
    if any(s is None for s in series):
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.5), sharey=True)
    for ax, scene, s, fig_no in zip(axes, scenes, series, ("Fig. 10", "Fig. 11")):
        qd = joint_velocities(s)
        for j in range(qd.shape[1]):
            ax.step(s.t[:-1], qd[:, j], where="post", label=f"θ{j + 1}")
        lam = load_problem(scene).scene.criterion.lam * 1e3
        ax.set_title(f"{scene} (λ = {lam:g} mm, {fig_no})")
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("joint velocity [rad/s]")
    axes[0].legend()
    return _save(fig, out)


def gpm_errors(view: ResultsView, out: Path) -> Path | None:
    """GPM end-point error over time at each sampling period (Fig. 15)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    drawn = 0
    colours = {0.01: "tab:blue", 0.005: "tab:orange", 0.001: "tab:green"}
    for method, style in (("gpm-adaptive", "-"), ("gpm", "--")):
        for period in (0.01, 0.005, 0.001):
            params = {"period": period, "psi": -1.0} if method == "gpm-adaptive" else {"period": period}
            cell = view.ok_cell("paper-gpm", method, **params)
            s = None if cell is None else view.series(cell.key)
            if s is None:
                continue
            ax.plot(s.t, tracking_errors(s) * 1e3, style, color=colours[period], label=f"{method}, {period * 1e3:g} ms")
            drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    ax.set_xlabel("t [s]")
    ax.set_ylabel("end-point error [mm]")
    ax.set_title("paper-gpm: GPM end-point error by sampling period (Fig. 15)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out)


def step_times(view: ResultsView, scene: str, out: Path) -> Path | None:
    """Per-step time by method (box plot of the per-step medians)."""
    c = view.cells
    cells = c[(c.scene == scene) & (c.status == "ok")].sort_values("label") if not c.empty else c
    if cells.empty:
        return None
    stored = [(label, view.series(k)) for label, k in zip(cells.label, cells.key)]
    stored = [(label, s) for label, s in stored if s is not None]
    if not stored:
        return None
    data = [s.step_s[1:] * 1e6 for _, s in stored]
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.boxplot(data, showfliers=False)
    ax.set_xticks(range(1, len(data) + 1), [label for label, _ in stored], rotation=20, ha="right", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("time per step [µs]")
    ax.set_title(f"{scene}: per-step time by method")
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, out)
