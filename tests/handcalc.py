"""Independent hand computations used as references by the tests (no redbench code)."""

from __future__ import annotations

import math

import numpy as np

L3R = (0.1, 0.1, 0.1)


def fk_3r_joints(q, lengths=L3R) -> np.ndarray:
    """Joint origins and tip of the paper's 3R: link i along (sin φi, cos φi), φi = θ1+…+θi."""
    pts = [np.zeros(2)]
    phi = 0.0
    for qi, li in zip(q, lengths):
        phi += qi
        pts.append(pts[-1] + li * np.array([math.sin(phi), math.cos(phi)]))
    return np.array(pts)


def fk_window_joints(q) -> np.ndarray:
    """K (post base), P, E, W of the reconstructed window manipulator (see the URDF)."""
    d2, t3, t4 = q
    k = np.array([-0.8485 + d2, 0.4])
    p = np.array([-0.8485 + d2, 1.2])
    e = p + 0.6 * np.array([math.cos(t3), math.sin(t3)])
    phi = t3 - math.pi / 4 - t4
    w = e + 0.6 * np.array([math.cos(phi), math.sin(phi)])
    return np.array([k, p, e, w])


def point_segment_distance(c, a, b) -> float:
    """Distance from point c to segment ab (paper §4's three cases)."""
    c, a, b = (np.asarray(v, float) for v in (c, a, b))
    ab, ac = b - a, c - a
    if ac @ ab <= 0:
        return float(np.linalg.norm(ac))
    if (c - b) @ (a - b) <= 0:
        return float(np.linalg.norm(c - b))
    cross = ab[0] * ac[1] - ab[1] * ac[0]
    return abs(cross) / float(np.linalg.norm(ab))


def central_difference(f, q, h=1e-6) -> np.ndarray:
    q = np.asarray(q, float)
    g = np.zeros_like(q)
    for i in range(len(q)):
        e = np.zeros_like(q)
        e[i] = h
        g[i] = (f(q + e) - f(q - e)) / (2 * h)
    return g
