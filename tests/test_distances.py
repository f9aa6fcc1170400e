import math

import numpy as np
import pytest

from redbench.problem.catalog import load_problem
from tests.handcalc import central_difference, fk_3r_joints, fk_window_joints, point_segment_distance


def random_configs(problem, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = problem.robot.q_lower, problem.robot.q_upper
    lo, hi = np.maximum(lo, -math.pi), np.minimum(hi, math.pi)
    return rng.uniform(lo, hi, size=(n, len(lo)))


@pytest.mark.parametrize("scene", ["paper-s1", "paper-s2"])
def test_dmin_is_centre_to_link_distance_on_3r(scene):
    problem = load_problem(scene)
    ev = problem.distances()
    centre = problem.scene.obstacles[0].centre[:2]
    radius = problem.scene.obstacles[0].radius
    for q in random_configs(problem, 200, 3):
        pts = fk_3r_joints(q)
        expected = min(point_segment_distance(centre, pts[i], pts[i + 1]) for i in range(3))
        assert ev.d_min(q) == pytest.approx(expected, abs=1e-12)
        assert ev.clearance(q) == pytest.approx(expected - radius, abs=1e-12)


def test_window_dmin_is_corners_to_links_we_and_ep():
    problem = load_problem("window")
    ev = problem.distances()
    corners = [o.centre[:2] for o in problem.scene.obstacles if o.shape == "point"]
    for q in random_configs(problem, 200, 4):
        _, p, e, w = fk_window_joints(q)
        expected = min(point_segment_distance(c, a, b) for c in corners for a, b in ((w, e), (e, p)))
        assert ev.d_min(q) == pytest.approx(expected, abs=1e-12)


def test_paper_s1_initial_dmin():
    problem = load_problem("paper-s1")
    ev = problem.distances()
    pts = fk_3r_joints(problem.q0)
    expected = min(point_segment_distance([0.085, 0.06], pts[i], pts[i + 1]) for i in range(3))
    assert ev.d_min(problem.q0) == pytest.approx(expected, abs=1e-12)
    assert expected * 1000 == pytest.approx(40.54, abs=0.01)


def _smooth_configs(problem, n, seed, margin=1e-4, near_q0=None):
    """Random configurations away from contact (gradients are defined there); with
    ``near_q0`` = σ (rad), perturbations of q0 instead (close to the obstacles)."""
    ev = problem.distances()
    out = []
    if near_q0:
        rng = np.random.default_rng(seed)
        candidates = problem.q0 + rng.normal(0.0, near_q0, size=(50 * n, problem.robot.nq))
    else:
        candidates = random_configs(problem, 50 * n, seed)
    for q in candidates:
        d = ev.raw_distances(q)
        if np.all(d > margin):
            out.append(q)
        if len(out) == n:
            break
    return out


@pytest.mark.parametrize("scene", ["paper-s2", "window", "panda-spheres"])
def test_pair_gradients_match_central_differences(scene):
    problem = load_problem(scene)
    ev, fd_ev = problem.distances(), problem.distances()
    for q in _smooth_configs(problem, 10, 7):
        grads = ev.all_gradients(q)
        for k in range(len(grads)):
            fd = central_difference(lambda x, k=k: fd_ev.raw_distances(x)[k], q, h=1e-6)
            np.testing.assert_allclose(grads[k], fd, atol=1e-6, err_msg=f"pair {k}")


@pytest.mark.parametrize("scene", ["paper-s2", "window", "panda-spheres"])
def test_criterion_gradient_matches_central_differences(scene):
    problem = load_problem(scene)
    ev, fd_ev = problem.distances(), problem.distances()
    crit = problem.criterion
    checked = 0
    for q in _smooth_configs(problem, 40, 11, near_q0=0.15):
        d, grad_d = ev.d_min_and_gradient(q)
        crit_d = fd_ev.criterion_distances(q)
        second = np.partition(crit_d, 1)[1] if len(crit_d) > 1 else np.inf
        if d > crit.lam or second - d < 1e-4:  # inactive, or closest pair ambiguous
            continue
        grad_h = crit.gradient(d, grad_d)
        fd = central_difference(lambda x: crit.value(fd_ev.d_min(x)), q, h=1e-7)
        scale = max(1.0, np.abs(fd).max())
        np.testing.assert_allclose(grad_h / scale, fd / scale, atol=1e-5)
        checked += 1
    assert checked >= 3


def test_criterion_value_follows_eq5():
    problem = load_problem("paper-s1")  # k_p = 1 per mm², λ = 45 mm
    crit = problem.criterion
    assert crit.value(0.040) == pytest.approx(25.0)
    assert crit.value(0.046) == 0.0
    assert crit.derivative(0.040) == pytest.approx(2 * (40 - 45) * 1000)  # per m


def test_boxes_are_their_own_size_in_this_process():
    """coal's Box support inflation (a process-wide static, coal#894) is pinned to 1 on import."""
    from redbench.problem.coal_state import box_support_is_exact

    assert box_support_is_exact()


ORDER_SCRIPT = """
import sys
import numpy as np
import redbench
from redbench.method.registry import make_method
for scene in sys.argv[1:-1]:  # the cells a worker ran before: their problems, with their box queries
    redbench.load_problem(scene)
problem = redbench.load_problem("ur5-rail-window")
np.save(sys.argv[-1], redbench.simulate(problem, make_method("stepwise", problem)).q)
"""


def test_a_cells_numbers_do_not_depend_on_the_cells_before_it(tmp_path):
    """The window scene's box queries, run first, once changed every later box distance of the process
    by ~1e-11 m and the UR5 trajectory by 3e-10 rad; now the two orders give the same bits."""
    import subprocess
    import sys

    runs = {}
    for name, before in (("alone", []), ("after", ["window", "panda-shelf"])):
        out = tmp_path / f"{name}.npy"
        subprocess.run([sys.executable, "-c", ORDER_SCRIPT, *before, str(out)], check=True)
        runs[name] = np.load(out)
    assert runs["alone"].tobytes() == runs["after"].tobytes()


PUSHED_IN_SCENE = """name = "pushed-in"
robot = "planar3r"
unit = "mm"
task_space = "xy"
q0 = ["pi/6", "pi/6", "pi/2"]

[[obstacles]]
name = "C"
shape = "circle"
centre = [85, 60]
diameter = 80

[[obstacles]]
name = "slab"
shape = "box"
centre = [-70, 150]
size = [200, 100, {z}]
criterion = false

[path]
duration = 1.0
parts = 10

[[path.segments]]
type = "line"
to = [146.6, 10]

[criterion]
k_p = 1.0
lambda = 45.0
dmin = "centre"
"""


@pytest.mark.parametrize("z_mm", [10, 1000])
def test_planar_penetration_is_the_in_plane_depth(tmp_path, z_mm):
    """The 3R straight up (q = 0: links on x = 0 from y = 0 to 0.3 m) crosses a box spanning x in [−170, 30] mm,
    y in [100, 200] mm: by hand, the smallest in-plane translation that frees it is 30 mm (+x), so the signed
    distance is −30 mm whatever the box's z side. (A 10 mm box read −5 mm, its z half-side, before planar
    obstacles were extruded.)"""
    scene = tmp_path / "pushed-in.toml"
    scene.write_text(PUSHED_IN_SCENE.format(z=z_mm))
    problem = load_problem(scene)
    report = problem.distances().report(np.zeros(3))
    slab = [p.distance for p in report.pairs if p.obstacle == "slab"]
    x_left, x_right = -0.17, 0.03
    expected = -min(0.0 - x_left, x_right - 0.0)
    assert min(slab) == pytest.approx(expected, abs=1e-9)
    assert report.clearance == pytest.approx(expected, abs=1e-9)


def test_planar_extrusion_keeps_positive_distances(tmp_path):
    """Clear of the box, the signed distance is the in-plane point-to-rectangle distance, by hand, for the file's
    thin box and after extrusion alike: here the 3R's first link (q = (π/2, 0, 0): along +x, y = 0) is 100 mm
    below the box's bottom face."""
    scene = tmp_path / "pushed-in.toml"
    scene.write_text(PUSHED_IN_SCENE.format(z=10))
    problem = load_problem(scene)
    report = problem.distances().report(np.array([math.pi / 2, 0.0, 0.0]))
    slab = min(p.distance for p in report.pairs if p.obstacle == "slab")
    assert slab == pytest.approx(0.1, abs=1e-12)
