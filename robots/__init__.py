"""Robot models (URDF + thin wrapper), analytic self-motion manifolds and scene files."""

from redbench.robots.base import Manifold, ManifoldPoint, Robot
from redbench.robots.registry import ROBOT_NAMES, load_robot

__all__ = ["ROBOT_NAMES", "Manifold", "ManifoldPoint", "Robot", "load_robot"]
