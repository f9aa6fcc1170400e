"""Scene families: deterministic instances, valid by independent checks, file errors, matrices, and
the statistics against scipy and hand computations."""

import hashlib
import json
import math
import os
import subprocess
import sys
import tomllib

import coal
import numpy as np
import pandas as pd
import pinocchio as pin
import pytest

import redbench
from redbench.errors import FamilyFileError
from redbench.problem.families import instance, resolve_family_path, summarise
from redbench.problem.family_file import family_json_schema
from redbench.reporting.family_stats import wilson
from redbench.running.matrix import load_matrix
from tests.test_bad_input_cli import one_line_error
from tests.test_bad_input_cli import redbench as redbench_cli

FAMILIES = ("planar3r-near-path", "panda-clutter", "window-opening", "panda-pose-clutter", "ur5-rail-clutter")


def digests(family: str, count: int) -> list[str]:
    path = resolve_family_path(family)
    return [hashlib.sha256(instance(path, i).text.encode()).hexdigest() for i in range(count)]


def geometry(text: str) -> str:
    """What makes two instances different scenes: q0, the obstacles, the path and the criterion, without the
    instance's name and description (which differ by construction)."""
    table = tomllib.loads(text)
    return json.dumps({k: table[k] for k in ("q0", "obstacles", "path", "criterion") if k in table}, sort_keys=True)


@pytest.mark.parametrize("family", FAMILIES)
def test_instances_are_the_same_in_a_fresh_process(family, tmp_path, monkeypatch):
    """Drawn anew in another process (an empty disk cache) and here (the disk cache off)."""
    code = ("import hashlib, json; from redbench.problem.families import instance, resolve_family_path; "
            f"p = resolve_family_path({family!r}); "
            "print(json.dumps([hashlib.sha256(instance(p, i).text.encode()).hexdigest() for i in range(12)]))")
    env = {**os.environ, "REDBENCH_CACHE_DIR": str(tmp_path / "cache")}
    fresh = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                      timeout=300, env=env).stdout)
    monkeypatch.setenv("REDBENCH_CACHE_DIR", "")
    assert fresh == digests(family, 12)
    path = resolve_family_path(family)
    assert len({geometry(instance(path, i).text) for i in range(12)}) == 12  # twelve different geometries
    assert len(list((tmp_path / "cache").rglob("*.json"))) == 12  # the other process kept what it drew


def test_the_disk_cache_returns_the_drawn_instance_and_redraws_a_damaged_file(tmp_path, monkeypatch):
    monkeypatch.setenv("REDBENCH_CACHE_DIR", str(tmp_path))
    path = resolve_family_path("window-opening")
    first = instance(path, 3)
    (cached,) = tmp_path.rglob("3.json")
    assert instance(path, 3) == first
    cached.write_text("{not json")
    assert instance(path, 3) == first


def _dls_reaches(robot, q0, points, rows, tol=1e-9):
    """An independent reach check: damped least squares on Pinocchio's FK and Jacobian, from q0 along the
    points, within the joint limits."""
    model, data, frame = robot.model, robot.model.createData(), robot.task_frame_id
    q = q0.copy()
    for point in points:
        for _ in range(200):
            pin.framesForwardKinematics(model, data, q)
            error = point[:rows] - data.oMf[frame].translation[:rows]
            if np.linalg.norm(error) < tol:
                break
            J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:rows]
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(rows), error), robot.q_lower, robot.q_upper)
        else:
            return False
    return True


@pytest.mark.parametrize("family, count", [("planar3r-near-path", 150), ("panda-clutter", 25), ("window-opening", 60),
                                           ("panda-pose-clutter", 8), ("ur5-rail-clutter", 8)])
def test_every_instance_is_valid_by_independent_checks(family, count):
    """q0 within the limits and at the path's start (FK); every path point reachable (the 3R: within its
    disc; the Panda: reached within the limits by damped least squares); every robot–obstacle pair clear
    at q0 (coal, pair by pair); every path point at least the family's margin from every obstacle's
    surface (point-to-sphere distance by hand)."""
    spec_margin = {"planar3r-near-path": 2e-3, "panda-clutter": 0.015, "window-opening": 20e-3,
                   "panda-pose-clutter": 0.02, "ur5-rail-clutter": 0.03}[family]
    for i in range(count):
        problem = redbench.load_problem(f"{family}#{i}")
        robot, rows = problem.robot, problem.robot.task_dim(problem.task_space)
        assert robot.within_limits(problem.q0)
        np.testing.assert_allclose(robot.task_point(problem.q0), problem.samples.points[0], atol=1e-12)
        points = problem.path.samples(60).points
        if robot.name == "planar3r":  # its workspace is the disc of radius l1 + l2 + l3 = 0.3 m (l1 = l2 = l3)
            assert np.linalg.norm(points[:, :2], axis=1).max() <= 0.3 + 1e-12
        elif problem.task_space == "pose":  # every sample solved by the analytic manifold, FK-checked
            manifold = robot.manifold("pose")
            for k in range(0, len(problem.samples), 10):
                target = problem.sample_target(problem.samples, k)
                interval = manifold.feasible_interval(target)
                assert interval is not None, f"{family}#{i}: sample {k} out of reach"
                q = next(p.q for b in manifold.branches
                         if (p := manifold.configuration(target, np.array([interval.low]), b)).feasible)
                placement = robot.frame_placement(q)
                assert np.linalg.norm(placement.translation - target.translation) < 1e-9
                assert np.linalg.norm(pin.log3(target.rotation.T @ placement.rotation)) < 1e-9
        else:
            assert _dls_reaches(robot, problem.q0, points, rows), f"{family}#{i}: path not reachable"
        geometry = problem.geometry_model
        placements = pin.GeometryData(geometry)
        pin.updateGeometryPlacements(robot.model, robot.model.createData(), geometry, placements, problem.q0)
        for pair in geometry.collisionPairs:
            a, b = geometry.geometryObjects[pair.first], geometry.geometryObjects[pair.second]
            result = coal.DistanceResult()
            pa, pb = placements.oMg[pair.first], placements.oMg[pair.second]
            coal.distance(a.geometry, coal.Transform3s(pa.rotation, pa.translation),
                          b.geometry, coal.Transform3s(pb.rotation, pb.translation), coal.DistanceRequest(), result)
            assert result.min_distance > 0, f"{family}#{i}: {a.name} touches {b.name} at q0"
        points = problem.path.samples(400).points
        for obstacle in problem.scene.obstacles:
            if obstacle.shape == "point":  # the window's corners: the criterion's points, not obstacles
                continue
            if obstacle.shape == "box":  # axis-aligned in the plane: the point-to-rectangle distance
                outside = np.maximum(np.abs(points[:, :2] - obstacle.centre[:2]) - obstacle.size[:2] / 2, 0.0)
                gaps = np.linalg.norm(outside, axis=1)
            else:
                gaps = np.linalg.norm(points - obstacle.centre, axis=1) - obstacle.radius
            assert gaps.min() >= spec_margin - 1e-12, f"{family}#{i}: path within {gaps.min()} of {obstacle.name}"


def test_rejections_are_counted_and_a_family_that_rejects_most_draws_is_an_error(tmp_path):
    summary = summarise(resolve_family_path("planar3r-near-path"), 100)
    assert summary.rejected > 0 and 0 < summary.rejected_share < 0.9
    assert sum(summary.reasons.values()) == summary.rejected
    text = resolve_family_path("planar3r-near-path").read_text()
    strict = tmp_path / "strict.toml"
    strict.write_text(text.replace("seed = 2010", "seed = 2010\nmax_rejected_share = 0.05"))
    with pytest.raises(FamilyFileError, match="draws rejected"):
        summarise(strict, 50)


@pytest.mark.parametrize("edit, key", [
    (("radius = [20, 40]", "radius = [40, 20]"), "obstacles.radius"),
    (("margin = 2 ", "margin = nan "), "obstacles.margin"),
    (("kinds = [", "colour = 1\nkinds = ["), "path.colour"),
    (('shape = "circle"', 'shape = "cube"'), "obstacles.shape"),
])
def test_a_bad_family_file_is_one_line_naming_the_key(tmp_path, edit, key):
    bad = tmp_path / "bad.toml"
    bad.write_text(resolve_family_path("planar3r-near-path").read_text().replace(*edit))
    with pytest.raises(FamilyFileError) as exc:
        redbench.load_problem(f"{bad}#0")
    assert f"key {key!r}" in str(exc.value) and str(bad) in str(exc.value)
    matrix = tmp_path / "m.toml"
    matrix.write_text(f'[[groups]]\nscenes = ["{bad}:3"]\nmethods = ["stepwise"]\n')
    one_line_error(redbench_cli("run", str(matrix), "--out", str(tmp_path / "out")), key, "bad.toml")
    assert not (tmp_path / "out").exists()


def test_the_committed_json_schema_is_the_current_one():
    committed = json.loads((resolve_family_path("planar3r-near-path").parent / "family.schema.json").read_text())
    assert committed == family_json_schema()


def test_a_matrix_expands_a_family_and_keeps_series_for_the_first_instances(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text('[[groups]]\nscenes = ["planar3r-near-path:12"]\nmethods = ["stepwise", "gpm"]\nseries = 5\n')
    cells = load_matrix(path).cells
    assert len(cells) == 24 and {c.scene for c in cells} == {f"planar3r-near-path#{i}" for i in range(12)}
    assert {c.scene for c in cells if c.keep_series} == {f"planar3r-near-path#{i}" for i in range(5)}
    again = load_matrix(path).cells
    assert [c.key for c in cells] == [c.key for c in again]


def test_a_matrix_takes_a_range_of_fresh_instances_for_a_confirmatory_run(tmp_path):
    """``FAMILY:START-END``: instances START … END (inclusive), the same draws as those indices anywhere else,
    disjoint from ``FAMILY:N``'s 0 … N−1; ``confirms`` names the exploratory matrix; a reversed range is one line
    naming the key."""
    from redbench.errors import MatrixFileError

    path = tmp_path / "m.toml"
    path.write_text('confirms = "families"\n[[groups]]\nscenes = ["planar3r-near-path:40-44"]\nmethods = ["gpm"]\n')
    matrix = load_matrix(path)
    assert matrix.confirms == "families"
    assert [c.scene for c in matrix.cells] == [f"planar3r-near-path#{i}" for i in range(40, 45)]
    early = tmp_path / "e.toml"
    early.write_text('[[groups]]\nscenes = ["planar3r-near-path:45"]\nmethods = ["gpm"]\n')
    same = {c.scene: c.key for c in load_matrix(early).cells}
    assert all(same[c.scene] == c.key for c in matrix.cells)  # the same instance, the same cell
    path.write_text('[[groups]]\nscenes = ["planar3r-near-path:44-40"]\nmethods = ["gpm"]\n')
    with pytest.raises(MatrixFileError, match="scenes.*START ≤ END"):
        load_matrix(path)


def test_wilson_interval_against_the_formula_and_known_values():
    """8/10 at 95 %: (0.4902, 0.9433) (Wilson 1927; Newcombe 1998 table I); the formula by hand for others."""
    rate = wilson(8, 10)
    assert (round(rate.low, 4), round(rate.high, 4)) == (0.4902, 0.9433)
    z = 1.959963984540054
    for k, n in ((0, 20), (3, 7), (974, 1000), (50, 50)):
        p = k / n
        centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
        low, high = (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)
        got = wilson(k, n)
        assert got.low == pytest.approx(low, abs=1e-12) and got.high == pytest.approx(high, abs=1e-12)


@pytest.mark.slow
@pytest.mark.reproduction
def test_the_committed_family_results_are_reproduced(tmp_path):
    """The first ten instances of planar3r-near-path × the paper's methods, run afresh, equal
    results/families/cells.csv in every non-timing column, and the report judges the claims over the
    family (the share with its interval) from the store."""
    # the built-ins only (stepwise, gpm*, qp): the peers on these instances are the peers matrix's subject. The
    # families matrix's own planar group and timing, on its first ten instances only (a matrix naming all 1000
    # would draw every instance of every family first: minutes on an empty instance cache)
    import tomllib

    from redbench.reporting.report import build_report
    from redbench.running.export import export
    from redbench.running.matrix import MATRICES_DIR
    from redbench.running.runner import run_matrix
    from tests.committed import assert_same_non_timing, committed_csv

    families = tomllib.loads((MATRICES_DIR / "families.toml").read_text())
    (group,) = [g for g in families["groups"] if g["scenes"] == ["planar3r-near-path:1000"]]
    methods = ", ".join(f'"{m}"' for m in group["methods"])
    assert not group.get("params")
    assert set(group["methods"]) == {"stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp"}
    (tmp_path / "ten.toml").write_text(f'name = "ten"\ntiming_repeats = {families["timing_repeats"]}\n[[groups]]\n'
                                       f'scenes = ["planar3r-near-path:10"]\nmethods = [{methods}]\n')
    run_matrix(load_matrix(tmp_path / "ten.toml"), tmp_path / "out", progress=False)
    export(tmp_path / "out", csv=tmp_path / "cells.csv")
    fresh = pd.read_csv(tmp_path / "cells.csv")
    committed = committed_csv("results/families/cells.csv")
    committed = committed[committed.scene.isin(set(fresh.scene))
                          & committed.method.isin(set(fresh.method))].reset_index(drop=True)
    assert len(fresh) == len(committed) == 50
    assert_same_non_timing(fresh, committed)
    text = build_report(tmp_path / "out")[0].read_text()
    assert "## Scene families" in text and "| planar3r-near-path | 1 |" in text
    assert (tmp_path / "out" / "figures" / "family_planar3r-near-path.png").is_file()
