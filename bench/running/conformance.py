"""Conformance kit for method authors: run ``check_method`` (one scene) or ``check_method_everywhere``
(every built-in scene the method can run) in your own tests.

Each check fails with its own message (an ``AssertionError`` naming the method, the scene and the
check):

* output: a finite configuration of shape ``(nq,)`` at every step;
* joint position limits respected (to 1e-12);
* tracking: the FK end point follows the path (max error within ``tracking_tolerance``, by default
  10 % of the path's length: a method that ignores its target fails, a loose one passes);
* the problem left unchanged: a deep fingerprint (robot model, limits and geometry, obstacle
  shapes, distance model, criterion, q0, path samples, scene defaults) before and after;
* determinism across fresh processes: a second run in a new interpreter (another process id,
  another hash seed) gives identical configurations;
* a time limit for the whole check (``time_limit``, s).
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import multiprocessing as mp
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np

from redbench.errors import MethodFailure
from redbench.method.interface import Method
from redbench.problem.fingerprint import changed_parts, problem_fingerprint
from redbench.running.simulate import Trajectory, simulate

DEFAULT_TIME_LIMIT_S = 120.0
TRACKING_FRACTION = 0.1


class _TimeLimit:
    """SIGALRM after ``seconds`` (main thread only; elsewhere no limit is enforced in-process)."""

    def __init__(self, seconds: float, what: str):
        self.seconds, self.what = seconds, what

    def __enter__(self):
        self.active = threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
        if self.active:
            def expired(signum, frame):
                raise AssertionError(f"{self.what}: exceeded the time limit of {self.seconds:g} s")

            self.previous = signal.signal(signal.SIGALRM, expired)
            signal.setitimer(signal.ITIMER_REAL, self.seconds)
        return self

    def __exit__(self, *exc) -> None:
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, self.previous)


def _class_spec(method: Method) -> tuple[str, str, str | None, dict]:
    cls = type(method)
    try:
        source = inspect.getsourcefile(cls)
    except TypeError:
        source = None
    return cls.__module__, cls.__qualname__, source, dict(method.p)


def _import_class(module: str, qualname: str, source: str | None):
    try:
        obj = importlib.import_module(module)
    except ImportError:
        if source is None:
            raise
        spec = importlib.util.spec_from_file_location(module, source)
        obj = importlib.util.module_from_spec(spec)
        sys.modules[module] = obj
        folder = str(Path(source).resolve().parent)
        sys.path.insert(0, folder)  # its sibling helpers import as they did where it was loaded (load_plugin_file)
        try:
            spec.loader.exec_module(obj)
        finally:
            sys.path.remove(folder)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def _fresh_process_run(spec: tuple, scene_path: str, conn) -> None:
    """In a new interpreter: load the scene and the method class anew, run once, send q back."""
    try:
        from redbench.problem.catalog import load_problem

        module, qualname, source, params = spec
        method = _import_class(module, qualname, source)(**params)
        conn.send(("ok", simulate(load_problem(scene_path), method).q))
    except BaseException as exc:  # report anything: the parent turns it into the check's message
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def _run_in_fresh_process(method: Method, scene_path: str, seconds: float, what: str) -> np.ndarray:
    context = mp.get_context("spawn")
    parent, child = context.Pipe(duplex=False)
    process = context.Process(target=_fresh_process_run, args=(_class_spec(method), scene_path, child), daemon=True)
    process.start()
    child.close()
    try:
        if not parent.poll(seconds):
            raise AssertionError(f"{what}: the run in a fresh process exceeded the time limit of {seconds:g} s")
        status, payload = parent.recv()
    except EOFError:
        raise AssertionError(f"{what}: the fresh process died (exit code {process.exitcode})") from None
    finally:
        if process.is_alive():
            process.kill()
        process.join(timeout=10)
    if status != "ok":
        raise AssertionError(f"{what}: the run in a fresh process failed: {payload}")
    return payload


def check_method(make: Callable[[], Method], problem, *, tracking_tolerance: float | None = None,
                 time_limit: float = DEFAULT_TIME_LIMIT_S, fresh_process: bool = True) -> Trajectory:
    """Run the conformance checks on one scene; ``make()`` returns a fresh, configured method.

    ``tracking_tolerance`` (m) bounds the max distance from the FK end point to the path (default
    10 % of the path's length); ``time_limit`` (s) bounds each run; ``fresh_process=False`` skips the
    cross-process determinism run (then two runs in this process are compared). Raises
    AssertionError naming the failed check; returns this process's trajectory."""
    method = make()
    what = f"{method.name or type(method).__name__} on {problem.name}"
    reason = type(method).cannot_run(problem)
    assert reason is None, f"{what}: the method declares it cannot run this scene: {reason}"
    pristine = problem_fingerprint(problem)
    handed = problem.private_copy()
    with _TimeLimit(time_limit, what):
        try:
            first = simulate(handed, method)
        except MethodFailure as exc:
            raise AssertionError(f"{what}: {exc}") from None
    changed = changed_parts(pristine, problem_fingerprint(handed))
    assert not changed, f"{what}: the method changed the problem it was handed: {', '.join(changed)}"
    robot = problem.robot
    low = np.nonzero(first.q < robot.q_lower - 1e-12)
    high = np.nonzero(first.q > robot.q_upper + 1e-12)
    for rows, cols in (low, high):
        assert len(rows) == 0, (f"{what}: joint position limits violated at step {rows[0]}, joint "
                                f"{robot.joint_names[cols[0]]} = {first.q[rows[0], cols[0]]:.6g}")
    errors = np.array([np.linalg.norm(robot.task_point(q) - x) for q, x in zip(first.q, first.samples.points)])
    tolerance = tracking_tolerance if tracking_tolerance is not None else TRACKING_FRACTION * problem.path.length
    k = int(np.argmax(errors))
    assert errors[k] <= tolerance, (f"{what}: does not follow the path: tracking error {errors[k]:.4g} m at step "
                                    f"{k} > {tolerance:.4g} m (pass tracking_tolerance= to change)")
    if fresh_process:
        again = _run_in_fresh_process(make(), str(problem.scene.path), time_limit, what)
        where = "between this process and a fresh one (seeded from the process id, the clock or the hash seed?)"
    else:
        with _TimeLimit(time_limit, what):
            again = simulate(problem.private_copy(), make()).q
        where = "between two runs in this process"
    same = again.shape == first.q.shape and np.array_equal(again, first.q)
    assert same, f"{what}: not deterministic: q differs {where}"
    return first


def check_method_everywhere(make: Callable[..., Method], **options) -> dict[str, Trajectory]:
    """``check_method`` on every built-in scene the method declares it can run; returns the
    trajectories by scene name (an AssertionError if it can run none). ``make()`` gives one configuration
    for every scene; ``make(problem)`` one per scene (gains for a scene in mm and one in m, say
    ``make_method(NAME, problem)``, which applies the scene's ``[methods.NAME]``)."""
    from redbench.problem.catalog import load_problem
    from redbench.problem.scene import scene_names

    positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    parameters = inspect.signature(make).parameters.values()
    per_scene = not inspect.isclass(make) and any(  # make(problem): one required positional parameter
        p.kind in positional and p.default is inspect.Parameter.empty for p in parameters)
    done = {}
    for name in scene_names():
        problem = load_problem(name)
        made = (lambda problem=problem: make(problem)) if per_scene else make
        if type(made()).cannot_run(problem) is None:
            done[name] = check_method(made, problem, **options)
    assert done, "the method declares it cannot run any built-in scene"
    return done
