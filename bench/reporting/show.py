"""``redbench show SCENE``: a scene's summary in its own unit, and an optional plot."""

from __future__ import annotations

from pathlib import Path

from redbench.problem.problem import Problem


def _self_motion_line(robot, task_space: str) -> str:
    joints = robot.self_motion_joints.get(task_space)
    if robot.manifold(task_space):
        return f"self-motion {', '.join(joints or ()) or 'the analytic coordinate'} (analytic manifold)"
    if not joints:
        return f"self-motion none: the {task_space} task leaves no joint free (methods that need it skip the scene)"
    return f"self-motion {', '.join(joints)} (numeric manifold)"


def describe(problem: Problem) -> str:
    """A plain-text summary: robot, q0, task point at q0, obstacles, path, initial d_min."""
    s = problem.scene
    u, scale = s.unit, s.scale
    robot = problem.robot
    fmt = lambda v: "(" + ", ".join(f"{x / scale:.2f}" for x in v) + ")"  # noqa: E731
    dims = 2 if robot.planar else 3
    report = problem.distances().report(problem.q0)
    lines = [
        f"scene      {s.name}{'  [coordinates reconstructed]' if s.reconstructed else ''}",
        f"file       {s.path}",
        f"about      {s.description}",
        f"robot      {robot.name} ({robot.nq} joints: {', '.join(robot.joint_names)}), task {s.task_space}, "
        f"frame {robot.task_frame}",
        _self_motion_line(robot, s.task_space),
        *([f"continuous {', '.join(robot.continuous_joints)}: read as revolute within ±2π rad"]
          if robot.continuous_joints else []),
        "q0         " + ", ".join(f"{n}={v:.6g}" for n, v in zip(robot.joint_names, problem.q0)),
        f"task point {fmt(robot.task_point(problem.q0)[:dims])} {u} at q0",
        "obstacles:",
    ]
    for o in s.obstacles:
        extra = {"circle": f"radius {o.radius / scale:.2f} {u}", "sphere": f"radius {o.radius / scale:.2f} {u}",
                 "cylinder": f"radius {o.radius / scale:.2f} {u}, length {o.length / scale:.2f} {u}",
                 "box": f"size {fmt(o.size)} {u}" if o.size is not None else "", "point": ""}[o.shape]
        lines.append(f"  {o.name:<20} {o.shape:<8} at {fmt(o.centre[:dims])} {u} {extra}"
                     f"{'' if o.criterion else '  (collision only)'}")
    lines += [
        f"path       {len(problem.path.segments)} segment(s), length {problem.path.length / scale:.2f} {u}, "
        f"from {fmt(problem.path.start[:dims])} to {fmt(problem.path.end[:dims])} {u}, "
        f"{problem.scene.duration:g} s, {len(problem.samples)} samples ({problem.scene.parts} parts)",
        f"criterion  k_p = {s.criterion.k_p * scale**2:g} per {u}^2, lambda = {s.criterion.lam / scale:g} {u}, "
        f"d_min = {s.criterion.dmin}",
        f"d_min(q0)  {report.d_min / scale:.2f} {u} (pair {report.pairs[report.d_min_pair].robot_geometry} / "
        f"{report.pairs[report.d_min_pair].obstacle}); clearance {report.clearance / scale:.2f} {u}; "
        f"H_v = {problem.criterion.value(report.d_min):.6g}",
    ]
    return "\n".join(lines)


def plot_scene(problem: Problem, out: Path) -> None:
    """Draw the robot at q0, the obstacles and the path (planar: x-y; spatial: 3-D)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from redbench.reporting.drawing import draw_obstacles, three_views

    s, scale = problem.scene, problem.scene.scale
    robot = problem.robot
    pts = robot.draw_points(problem.q0) / scale
    path = problem.path.samples(200).points / scale
    samples = problem.samples.points / scale
    if robot.planar:
        fig, ax = plt.subplots(figsize=(6, 6))
        draw_obstacles(ax, s.obstacles, scale, names=True)
        ax.plot(path[:, 0], path[:, 1], "b-", lw=1, label="path")
        ax.plot(samples[:, 0], samples[:, 1], "b.", ms=4)
        ax.plot(pts[:, 0], pts[:, 1], "ko-", lw=2, label="robot at q0")
        ax.set_aspect("equal")
        ax.set_xlabel(f"x [{s.unit}]")
        ax.set_ylabel(f"y [{s.unit}]")
    else:  # three orthogonal views, as in the report
        def draw(ax, i, j):
            draw_obstacles(ax, s.obstacles, scale, names=True, axes=(i, j))
            ax.plot(path[:, i], path[:, j], "b-", lw=1, label="path")
            ax.plot(pts[:, i], pts[:, j], "ko-", lw=2, label="robot at q0")

        fig, axes = three_views(s.unit, draw)
        fig.suptitle(f"{s.name}: robot at q0, obstacles and path")
        ax = axes[0]
    if robot.planar:
        ax.set_title(f"{s.name}: robot at q0, obstacles and path")
    ax.legend(loc="best")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
