"""``redbench best DIR``: the best achievable of every scene of a store with a 1-D self-motion manifold (and of
its families' first instances), computed by ``best_achievable`` (or read from its disk cache), and on every one
without such a manifold a certified achievable trajectory (``certified_bound``), stored beside the cells; kept
apart from the dynamic programme so that an edit here keeps the cached optima."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from redbench.analysis.best_achievable import (
    OBJECTIVES,
    NotAvailable,
    assumed_limits,
    best_achievable,
    scaled_objective,
)
from redbench.analysis.certified_bound import STARTS

# where a scene's velocity limits are assumed (not published), its optima are also stored at these fractions of
# them, as OBJECTIVE@SCALE (hand-made scenes only: a family's instances share their robot's assumption)
SENSITIVITY_SCALES = (0.2, 0.5)


def _scene_paths(run: dict | None, names: set[str]) -> tuple[dict[str, str], str]:
    """Scene name → the file the run's matrix took it from, for scenes given by path (a store keeps the
    names), and why none could be found ('' if the matrix loads): the matrix file is gone or no longer loads (a
    scene file moved); the names are then looked up as built-ins."""
    from redbench.errors import RedbenchError
    from redbench.running.matrix import load_matrix

    path = (run or {}).get("matrix_path")
    if not names or not path:
        return {}, ""
    if not Path(path).is_file():
        return {}, f"the run's matrix file {path} is gone"
    try:
        matrix = load_matrix(path, draw_instances=False)
    except RedbenchError as exc:
        return {}, f"the run's matrix no longer loads: {exc}"
    return {c.scene: c.scene_path for c in matrix.cells if c.scene in names}, ""


def _optima_of(scene: str, source: str, starts: int = STARTS) -> list[dict]:
    """Every optimum of one scene (``source`` its name or file), computed or read from the disk cache, one dict per
    objective: scene, objective, and the Optimum with its seconds, or the reason it is not available; without a 1-D
    manifold, the certified achievable trajectory from ``starts`` starts instead (a picklable job for a worker
    process)."""
    import time

    from redbench.errors import RedbenchError
    from redbench.problem.catalog import load_problem

    try:
        problem = load_problem(source)
    except RedbenchError as exc:
        return [{"scene": scene, "objective": "–", "reason": f"cannot load the scene: {exc}"}]
    from redbench.problem.instance_names import family_of

    digest = hashlib.sha256(problem.scene.content).hexdigest()[:16]
    out = []
    sensitivity = family_of(scene) == scene and assumed_limits(problem)
    for scale in (1.0, *(SENSITIVITY_SCALES if sensitivity else ())):
        landscapes: list = []  # the states, computed once for every objective at these limits
        for objective in OBJECTIVES:
            start = time.perf_counter()
            try:
                optimum = best_achievable(problem, objective, landscapes, limit_scale=scale)
            except NotAvailable as exc:
                out.append({"scene": scene, "objective": objective, "reason": str(exc)})
                # a certified achievable trajectory instead (a family instance only when asked for by --instances)
                out.append(_certified_of(scene, problem, digest, starts))
                return out
            name = scaled_objective(objective, scale)
            out.append({"scene": scene, "objective": name, "digest": digest,
                        "optimum": dataclasses.replace(optimum, objective=name),
                        "seconds": time.perf_counter() - start})
    return out


def _certified_of(scene: str, problem, digest: str, starts: int) -> dict:
    """The certified achievable trajectory of a scene without a 1-D manifold (``certified_bound``, from ``starts``
    starts), as a row."""
    import time

    from redbench.analysis.certified_bound import certified_optimum

    start = time.perf_counter()
    optimum = certified_optimum(problem, starts)
    return {"scene": scene, "objective": optimum.objective, "digest": digest, "optimum": optimum,
            "seconds": time.perf_counter() - start}


def store_optima(directory, instances: int = 0, progress=None, families: tuple[str, ...] = (),
                 workers: int = 1, starts: int = STARTS) -> list[dict]:
    """Compute (or read from the disk cache) the optima of every scene of a store's latest run that has a 1-D
    analytic manifold and the certified achievable trajectory (from ``starts`` starts) of every one without, for
    the hand-made scenes and the first ``instances`` instances of each family in it (of ``families`` only, when
    given), on ``workers`` processes, and store them beside the cells (table ``optima``, written by this process
    alone). Returns one row per scene and objective: scene, objective, value, grid, bound, seconds, or the reason
    it is not available."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from redbench.problem.instance_names import family_of, split_instance_name
    from redbench.problem.scene import scene_names
    from redbench.running.lifetime import pool_worker_start
    from redbench.running.store import Store

    store = Store(directory)
    try:
        latest = store.latest_run()
        cells = store.cells(None if latest is None else latest["id"])
        scenes = sorted({c["scene"] for c in cells})
        chosen = [s for s in scenes if family_of(s) == s or (split_instance_name(s)[1] < instances
                                                              and (not families or family_of(s) in families))]
        paths, lost = _scene_paths(latest, {s for s in chosen if family_of(s) == s})
        known = set(scene_names())
        out = [{"scene": scene, "objective": "–", "reason": f"cannot load the scene: {lost}"}
               for scene in chosen if lost and scene not in paths and family_of(scene) == scene and scene not in known]
        jobs = [(scene, paths.get(scene, scene), starts) for scene in chosen if scene not in {r["scene"] for r in out}]
        if workers > 1 and len(jobs) > 1:
            # spawned, not forked: a worker inherits no open store or library threads
            # each worker dies with this process (a SIGKILL of it leaves none behind)
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                                       initializer=pool_worker_start)
            results = pool.map(_optima_of, *zip(*jobs))
        else:
            pool, results = None, (_optima_of(*job) for job in jobs)
        try:
            for rows in results:
                for row in rows:
                    out.append(_stored(store, row))
                    if progress and "value" in out[-1]:
                        progress(out[-1])
        except BaseException:  # Ctrl-C, SIGTERM (lifetime.Terminated) or an error: stop the workers, not wait
            if pool is not None:
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.kill()
            raise
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        return out
    finally:
        store.close()


def _stored(store, row: dict) -> dict:
    """One objective's result written to the store (a finite optimum) or said (never a number where no
    trajectory fits the limits); the row the caller prints."""
    if "optimum" not in row:
        return row
    scene, objective, optimum = row["scene"], row["objective"], row["optimum"]
    if not np.isfinite(optimum.value):
        store.delete_optimum(scene, objective)
        from redbench.analysis.certified_bound import OBJECTIVE as CERTIFIED

        reason = ("no start's optimised trajectory tracked the path within every limit: nothing certified"
                  if objective == CERTIFIED else
                  "no trajectory on q0's branch keeps every joint within its velocity limit at every sample")
        return {"scene": scene, "objective": objective, "reason": reason}
    store.write_optimum(scene, row["digest"], optimum, row["seconds"])
    return {"scene": scene, "objective": objective, "value": optimum.value, "grid": optimum.grid,
            "bound": optimum.bound, "seconds": row["seconds"]}
