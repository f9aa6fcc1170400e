"""Drawing helpers shared by ``redbench show --plot`` and the report's figures."""

from __future__ import annotations

from matplotlib.patches import Circle, Rectangle

# the three orthogonal views of a spatial scene: (title, (horizontal axis, vertical axis)), 0 = x, 1 = y, 2 = z
THREE_VIEWS = (("top (x-y)", (0, 1)), ("front (x-z)", (0, 2)), ("side (y-z)", (1, 2)))


def three_views(unit: str, draw):
    """A figure of the ``THREE_VIEWS`` of a spatial scene: in each, the obstacles (``draw_obstacles``),
    then ``draw(ax, i, j)`` (the caller's path and robot on world axes i, j, in ``unit``), equal aspect,
    axis labels and the view's title. Returns ``(figure, axes)``."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, (label, (i, j)) in zip(axes, THREE_VIEWS):
        draw(ax, i, j)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{'xyz'[i]} [{unit}]")
        ax.set_ylabel(f"{'xyz'[j]} [{unit}]")
        ax.set_title(label)
    return fig, axes


def draw_obstacles(ax, obstacles, scale: float, names: bool = False, axes: tuple[int, int] = (0, 1)) -> None:
    """Obstacles in the file's unit (``scale`` m per unit), projected on the world ``axes`` (0 = x,
    1 = y, 2 = z; default the x-y plane): circles and spheres as discs, boxes as rectangles (their
    axis-aligned extent; a turned box is drawn unturned), points as crosses."""
    i, j = axes
    for o in obstacles:
        c = o.centre / scale
        if o.shape in ("circle", "sphere", "cylinder"):
            ax.add_patch(Circle((c[i], c[j]), o.radius / scale, color="tab:red", alpha=0.4))
        elif o.shape == "box":
            w, h = o.size[i] / scale, o.size[j] / scale
            ax.add_patch(Rectangle((c[i] - w / 2, c[j] - h / 2), w, h, color="tab:gray", alpha=0.3))
        else:
            ax.plot(c[i], c[j], "kx")
        if names:
            ax.annotate(o.name, (c[i], c[j]))
