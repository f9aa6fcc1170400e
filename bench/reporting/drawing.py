"""Drawing helpers shared by ``redbench show --plot`` and the report's figures."""

from __future__ import annotations

from matplotlib.patches import Circle, Rectangle


def draw_obstacles(ax, obstacles, scale: float, names: bool = False) -> None:
    """Planar obstacles in the file's unit (``scale`` m per unit): circles and spheres as
    discs, boxes as rectangles, points as crosses."""
    for o in obstacles:
        c = o.centre / scale
        if o.shape in ("circle", "sphere", "cylinder"):
            ax.add_patch(Circle(c[:2], o.radius / scale, color="tab:red", alpha=0.4))
        elif o.shape == "box":
            w, h = o.size[0] / scale, o.size[1] / scale
            ax.add_patch(Rectangle((c[0] - w / 2, c[1] - h / 2), w, h, color="tab:gray", alpha=0.5))
        else:
            ax.plot(c[0], c[1], "kx")
        if names:
            ax.annotate(o.name, c[:2])
