"""The ``redbench`` command."""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import sqlite3
import sys
from pathlib import Path

from redbench.errors import RedbenchError
from redbench.outputs import writing


def _cmd_scenes(args: argparse.Namespace) -> int:
    """Every scene file, the broken ones named with their error (exit 1 if there is one)."""
    from redbench.problem.scene import read_scene, scene_names

    broken = 0
    for name in scene_names():
        try:
            scene = read_scene(name)
        except RedbenchError as exc:
            broken += 1
            print(f"{name:<20} (broken: {exc})")
            continue
        print(f"{name:<20} {scene.robot:<20} {scene.description}")
    return 1 if broken else 0


def _list_files(what: str) -> int:
    """Every family or matrix file with its description (a matrix with its cell count, counted from each family's
    declared n, nothing drawn); a broken file is named with its error and the rest listed (exit 1 if any)."""
    from redbench.problem.families import family_names, load_family, resolve_family_path
    from redbench.running.matrix import MATRICES_DIR, load_matrix, matrix_names

    broken = 0
    for name in family_names() if what == "families" else matrix_names():
        try:
            if what == "families":
                line = load_family(resolve_family_path(name)).description
            else:
                matrix = load_matrix(MATRICES_DIR / f"{name}.toml", draw_instances=False)  # not a file here
                line = f"{len(matrix.cells):>5} cells  {matrix.description}"
        except RedbenchError as exc:
            broken += 1
            line = f"(broken: {exc})"
        print(f"{name:<{22 if what == 'families' else 12}} {line}")
    return 1 if broken else 0


def _cmd_show(args: argparse.Namespace) -> int:
    from redbench.method.registry import check_scene_method_defaults
    from redbench.problem.catalog import load_problem
    from redbench.reporting.show import describe, plot_scene

    if args.plot and Path(args.plot).is_dir():
        raise RedbenchError(f"--plot {args.plot}: a folder; give a file name such as {Path(args.plot) / 'scene.png'}")
    if args.scene_file and Path(args.scene_file).is_dir():
        raise RedbenchError(f"--scene-file {args.scene_file}: a folder; give a file name")
    problem = load_problem(args.scene)
    check_scene_method_defaults(problem.scene)
    print(describe(problem))
    if args.plot:
        plot_scene(problem, Path(args.plot))
        print(f"plot       {args.plot}")
    if args.scene_file:
        Path(args.scene_file).write_bytes(problem.scene.content)
        print(f"scene file {args.scene_file}")
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    import json

    from redbench.problem.family_file import family_json_schema

    print(json.dumps(family_json_schema(), indent=2))
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    if args.what == "scenes":
        return _cmd_scenes(args)
    if args.what == "robots":
        from redbench.robots.registry import ROBOT_NAMES, plugin_robots, refused_plugin_robots

        plugins = plugin_robots()
        for name, value in sorted(refused_plugin_robots().items()):
            print(f"{name:<22} refused: robot plugin ({value}) takes the name of a built-in robot; rename its "
                  "entry point")
        for name in sorted({*ROBOT_NAMES, *plugins}):
            print(f"{name:<22} {'built-in' if name in ROBOT_NAMES else f'robot plugin ({plugins[name]})'}")
        return 0
    if args.what in ("families", "matrices"):
        return _list_files(args.what)
    from redbench.method.registry import REFUSED, method_sources

    sources, unavailable = method_sources(args.plugin or ())
    for what, reason in sorted(REFUSED.items()):
        print(f"{what}  ({reason})")
    for name in sorted(set(sources) | set(unavailable)):
        if name in unavailable:
            print(f"{name}  (cannot load: {unavailable[name]})")
            continue
        cls = sources[name].cls
        missing = [d for d in cls.requires.dependencies if importlib.util.find_spec(d) is None]
        note = f"  (unavailable here: needs {', '.join(missing)}; {cls.requires.install_hint})" if missing else ""
        print(f"{name}: {cls.summary}  [{sources[name].origin}]{note}")
        for param in cls.params:
            print(f"    {param.describe()}")
    return 0


def check_scheduler_address(address: str, executor: str) -> None:
    """``--scheduler`` only with ``--executor dask``, and an address Dask can parse (``tcp://HOST:PORT``)."""
    if executor != "dask":
        raise RedbenchError(f"--scheduler {address} is for --executor dask (this run's executor: {executor}); add "
                            "--executor dask or drop --scheduler")
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise RedbenchError(f"--scheduler {address!r} is not a Dask scheduler address ({exc}); expected "
                            "tcp://HOST:PORT") from None


def _cmd_run(args: argparse.Namespace) -> int:
    from redbench.running.export import cells_frame, summary_table
    from redbench.running.matrix import load_matrix
    from redbench.running.runner import run_matrix

    if args.scheduler:
        check_scheduler_address(args.scheduler, args.executor)
    if args.verbose:  # the workers inherit it (running.library_logs)
        os.environ["REDBENCH_VERBOSE"] = "1"
    matrix = load_matrix(args.matrix, only=args.only, extra_plugins=tuple(args.plugin or ()))
    out = Path(args.out) if args.out else Path("results") / matrix.name
    print(f"matrix {matrix.name}: {len(matrix.cells)} cells -> {out}/results.sqlite", file=sys.stderr)
    summary = run_matrix(matrix, out, workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                         rerun=args.rerun, timeout=args.timeout)
    print(f"ran {summary.ran} cells ({summary.skipped_stored} already stored), {summary.failures} not ok"
          f"{'; interrupted: every finished cell is stored' if summary.interrupted else ''}", file=sys.stderr)
    stored = cells_frame(out)  # the whole matrix as stored, not only the cells run by this call
    print(summary_table(stored))
    if summary.interrupted:
        return 143 if summary.signal == "SIGTERM" else 130
    if summary.crashed:
        from redbench.running.cell import PLUGIN_CODE

        by_plugin = int(stored["message"].fillna("").str.contains(PLUGIN_CODE, regex=False).sum())
        print(f"redbench: {summary.crashed} cell(s) crashed (a bug in a method or the suite; see the messages "
              f"in the table above)" + (f"; {by_plugin} by an exception in a plugin's own code, its file:line in "
                                        "the message" if by_plugin else ""), file=sys.stderr)
        return 1
    if summary.ran and summary.failures == summary.ran:
        first = next((r for r in stored.itertuples() if r.status not in ("ok", "skipped")), None)
        print(f"redbench: every one of the {summary.ran} cells run is not ok"
              + (f"; the first, {first.scene}/{first.method}: {first.status}: {first.message}" if first else ""),
              file=sys.stderr)
        return 1
    if args.strict:
        bad = stored[stored.status.isin(["failed", "timeout", "crashed"])]
        if len(bad):
            counts = ", ".join(f"{n} {status}" for status, n in sorted(bad.status.value_counts().items()))
            print(f"redbench: {len(bad)} of the matrix's {len(stored)} stored cells are not ok ({counts}) (--strict)",
                  file=sys.stderr)
            return 1
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from redbench.running.export import export

    if not args.csv and not args.parquet:
        raise RedbenchError("export: give --csv FILE and/or --parquet FILE")
    from redbench.running.export import subset_note

    frame = export(args.dir, args.csv, args.parquet, all_runs=args.all)
    note = "" if args.all else subset_note(args.dir)
    print(f"{len(frame)} cells written to {', '.join(str(p) for p in (args.csv, args.parquet) if p)}"
          + (f" ({note})" if note else ""))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from redbench.reporting.report import build_report

    with writing("the report in", args.dir, "the store and any earlier report.md and report.html are unchanged"):
        md, html = build_report(args.dir)
    appendix = md.with_name("appendix.md")  # a run with families: the report's second file
    also = f", {appendix} and {appendix.with_suffix('.html')}" if appendix.is_file() else ""
    print(f"wrote {md} and {html}{also}")
    return 0


def _cmd_best(args: argparse.Namespace) -> int:
    from redbench.analysis.certified_bound import OBJECTIVE as CERTIFIED
    from redbench.analysis.store_optima import store_optima
    from redbench.problem.families import family_names
    from redbench.running.lifetime import Terminated, sigterm_as_interrupt
    from redbench.running.runner import check_workers

    def shown(row: dict) -> None:
        certified = row["objective"] == CERTIFIED
        scale, unit = (1e3, "mm") if certified or row["objective"].startswith("max_min_clearance") else (1.0, "")
        how = (f"at least, best of {row['grid']} start{'s' if row['grid'] != 1 else ''}" if certified else
               f"grid {row['grid']:>5} bound {row['bound'] * scale:.3g}")
        print(f"{row['scene']:<28} {row['objective']:<18} {row['value'] * scale:12.6g} {unit:<3} {how}  "
              f"{row['seconds']:.1f} s", flush=True)

    if not (Path(args.dir) / "results.sqlite").is_file():  # as report, explore and export: nothing is created
        raise RedbenchError(f"no results store at {Path(args.dir) / 'results.sqlite'}; run a matrix into it first")
    unknown = sorted(set(args.family or ()) - set(family_names()))
    if unknown:
        raise RedbenchError(f"--family {unknown[0]!r}: unknown family; known: {', '.join(family_names())}")
    stored = []
    try:
        with sigterm_as_interrupt():
            rows = store_optima(args.dir, instances=args.instances, progress=lambda row: (stored.append(row),
                                                                                          shown(row)),
                                families=tuple(args.family or ()), workers=check_workers(args.workers),
                                starts=args.starts or CERTIFIED_STARTS)
    except KeyboardInterrupt as exc:
        print(f"redbench: interrupted: the {len(stored)} optima finished are stored in "
              f"{Path(args.dir) / 'results.sqlite'}; run `redbench best {args.dir}` again for the rest",
              file=sys.stderr)
        return 143 if isinstance(exc, Terminated) else 130
    for row in rows:
        if "reason" in row:
            print(f"{row['scene']:<28} not available: {row['reason']}")
    print(f"{sum('value' in r for r in rows)} optima stored in {Path(args.dir) / 'results.sqlite'}; `redbench report "
          f"{args.dir}` shows every method's gap to them")
    return 0


def _cmd_check_robot(args: argparse.Namespace) -> int:
    """The robot conformance check (``redbench.robots.conformance``): one line per problem, exit 1 if any."""
    from redbench.problem.catalog import load_problem
    from redbench.robots import load_robot
    from redbench.robots.conformance import check_robot
    from redbench.robots.registry import robot_names

    if args.name in robot_names():
        robot = load_robot(args.name)
    else:  # a scene file, a built-in scene or FAMILY#i: the robot it names, inline robots included
        try:
            robot = load_problem(args.name).robot
        except RedbenchError as exc:
            raise RedbenchError(f"check-robot {args.name}: not a robot ({', '.join(robot_names())}) nor a scene "
                                f"that loads: {exc}") from None
    problems = check_robot(robot, samples=args.samples)
    for problem in problems:
        print(f"{args.name}: {problem}")
    print(f"{args.name}: " + (f"{len(problems)} problem(s)" if problems else
                              f"conforms (structure, task, collision geometry, FK, manifold round trip over "
                              f"{args.samples} configurations)"))
    return 1 if problems else 0


def _cmd_explore(args: argparse.Namespace) -> int:
    from redbench.reporting.explorer.site import build_site

    with writing("the explorer site", args.out or Path(args.dir) / "explore",
                 "the store and any earlier site are unchanged (the site is built aside, then moved in)"):
        index, built = build_site(args.dir, args.out, baseline=args.baseline, threshold=args.threshold)
    compared = "" if built["regressions"] is None else f", {built['regressions']} regression(s) against {args.baseline}"
    print(f"wrote {index}: {built['cells']} cells, {built['series']} with series, {built['bytes'] / 1e6:.1f} MB"
          f"{compared}")
    return 0


def _cmd_perf(args: argparse.Namespace) -> int:
    from redbench.method.registry import discover_methods
    from redbench.perf.timing import BUILT_IN, DEFAULT_SCENES, describe, run_perf

    known, _ = discover_methods()
    unknown = [m for m in args.methods or () if m not in known]
    if unknown:
        raise RedbenchError(f"--methods {unknown[0]!r}: unknown method; known: {', '.join(sorted(known))}")
    scenes = tuple(args.scenes) or DEFAULT_SCENES
    results, per_pair = run_perf(scenes, tuple(args.methods or BUILT_IN), args.rounds, args.json, args.pair_scaling)
    for figures in results:
        print(describe(figures))
    if per_pair:
        print("cost per robot-obstacle pair and step (panda-spheres with 8 vs 32 spheres): "
              + ", ".join(f"{name} {us:.2f} us" for name, us in per_pair.items()))
    if args.json:
        print(f"wrote {args.json}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from redbench.reporting.compare import compare, compare_methods, describe, describe_methods

    if args.methods:
        if args.b:
            raise RedbenchError(f"compare {args.a} {args.b} --methods: give one store with --methods (two methods "
                                "in it), or two stores without")
        changes = compare_methods(args.a, *args.methods, threshold=args.threshold, timing=args.timing)
        print(describe_methods(changes, *args.methods, args.threshold))
        if args.csv:
            with writing("the comparison", args.csv, "the store is unchanged"):
                changes.to_csv(args.csv, index=False, float_format="%.9g")
        return 1 if args.fail_on_regression and changes.regression.any() else 0
    if not args.b:
        raise RedbenchError(f"compare {args.a}: give a second store B, or --methods A B to compare two methods of "
                            "this one")
    result = compare(args.a, args.b, threshold=args.threshold, timing=args.timing)
    print(describe(result, args.threshold))
    if args.csv:
        result.changes.to_csv(args.csv, index=False, float_format="%.9g")
    return 1 if args.fail_on_regression and len(result.regressions) else 0


def _argument_type(convert, valid, expected: str):
    """An argparse type: ``convert(text)`` that ``valid`` accepts, else "expected …, got 'text'"."""

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            value = None
        if value is None or not valid(value):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
        return value

    parse.__name__ = expected
    return parse


positive_seconds = _argument_type(float, lambda v: math.isfinite(v) and v > 0, "a positive number of seconds")
fraction = _argument_type(float, lambda v: math.isfinite(v) and v >= 0, "a finite number >= 0")
positive_int = _argument_type(int, lambda v: v >= 1, "a positive integer")
# caps on the counts a user types: far above any use, low enough that a slip of the keyboard cannot hang a run
MAX_SAMPLES, MAX_ROUNDS, MAX_INSTANCES, MAX_STARTS = 100_000, 10_000, 100_000, 64
CERTIFIED_STARTS = 8  # redbench.analysis.certified_bound.STARTS, without importing the solvers to parse a command


def bounded_int(low: int, high: int):
    """An argparse type: an integer in [low, high]."""
    return _argument_type(int, lambda v: low <= v <= high, f"an integer in [{low}, {high}]")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="redbench", description="Benchmark redundancy-resolution methods.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("scenes", help="list the scenes").set_defaults(func=_cmd_scenes)
    lister = sub.add_parser("list", help="list methods (with parameters) or scenes")
    lister.add_argument("what", choices=("methods", "scenes", "matrices", "families", "robots"))
    lister.add_argument("--plugin", action="append", metavar="FILE.py", help="also load methods from this file")
    lister.set_defaults(func=_cmd_list)
    check = sub.add_parser("check-robot", help="the robot conformance check: a built-in, a robot plugin, or the "
                                               "robot of a scene (a file, a name or FAMILY#i; inline robots too)")
    check.add_argument("name", help="robot name (redbench list robots), or a scene file, name or FAMILY#i")
    check.add_argument("--samples", type=bounded_int(1, MAX_SAMPLES), default=200, metavar="N",
                       help="random configurations for FK and the manifold round trip (default 200)")
    check.set_defaults(func=_cmd_check_robot)
    show = sub.add_parser("show", help="describe a scene (robot, q0, obstacles, path, d_min)")
    show.add_argument("scene", help="scene name, path to a scene TOML file, or FAMILY#i (instance i of a family)")
    show.add_argument("--plot", metavar="FILE.png", help="draw the robot at q0, the obstacles and the path")
    show.add_argument("--scene-file", metavar="FILE.toml",
                      help="write the scene as a plain scene file (for FAMILY#i: the drawn instance)")
    show.set_defaults(func=_cmd_show)
    schema = sub.add_parser("schema", help="print the JSON Schema of a file format")
    schema.add_argument("format", choices=("family",))
    schema.set_defaults(func=_cmd_schema)
    run = sub.add_parser("run", help="run a benchmark matrix into a results store")
    run.add_argument("matrix", help="matrix name (bench/matrices/) or path to a matrix TOML file")
    run.add_argument("--out", metavar="DIR", help="results directory (default results/<matrix name>/)")
    run.add_argument("--verbose", action="store_true",
                     help="also print what the libraries log (Drake, toppra); without it each cell counts their "
                          "warnings (library_log_warnings in its diagnostics)")
    run.add_argument("--workers", type=positive_int, default=1,
                     help="worker processes (default 1; capped at the processors available)")
    run.add_argument("--executor", choices=("local", "inline", "dask"), default="local",
                     help="local: managed worker processes (default); inline: in this process, for debugging; "
                          "dask: a Dask scheduler")
    run.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: a LocalCluster)")
    run.add_argument("--only", metavar="PATTERN", help="run only cells whose id matches (glob or substring)")
    run.add_argument("--rerun", choices=("failed", "all"), help="rerun stored cells: the non-ok ones, or all")
    run.add_argument("--timeout", type=positive_seconds, metavar="SECONDS",
                     help="time limit per cell (a cell past it is stopped, its worker killed)")
    run.add_argument("--strict", action="store_true",
                     help="exit 1 if any cell failed or timed out (crashed cells always give exit 1)")
    run.add_argument("--plugin", action="append", metavar="FILE.py",
                     help="also load methods from this file (repeatable; as the matrix's plugins key)")
    run.set_defaults(func=_cmd_run)
    exp = sub.add_parser("export", help="write one row per cell to CSV and/or Parquet")
    exp.add_argument("dir", help="results directory")
    exp.add_argument("--csv", metavar="FILE")
    exp.add_argument("--parquet", metavar="FILE")
    exp.add_argument("--all", action="store_true", help="every stored cell, not only the latest run's matrix")
    exp.set_defaults(func=_cmd_export)
    rep = sub.add_parser("report", help="write DIR/report.md and DIR/report.html from the store")
    rep.add_argument("dir", help="results directory")
    rep.set_defaults(func=_cmd_report)
    best = sub.add_parser("best", help="the best achievable trajectory on each 1-D self-motion manifold of a store's "
                                       "scenes (dynamic programming), stored beside its cells for the report")
    best.add_argument("dir", help="results directory")
    best.add_argument("--instances", type=bounded_int(0, MAX_INSTANCES), default=0, metavar="N",
                      help="also the first N instances of each scene family in the store (default 0)")
    best.add_argument("--family", action="append", metavar="NAME",
                      help="only these families' instances (repeatable; default: every family in the store)")
    best.add_argument("--workers", type=positive_int, default=1, metavar="N",
                      help="scenes computed on N processes at once (default 1); the store is written by one")
    best.add_argument("--starts", type=bounded_int(1, MAX_STARTS), default=None, metavar="N",
                      help=f"starting trajectories of the certified bound on a hand-made scene without a 1-D "
                           f"manifold (default {CERTIFIED_STARTS}, at most {MAX_STARTS})")
    best.set_defaults(func=_cmd_best)
    explore = sub.add_parser("explore", help="write a static results explorer (HTML) for a store")
    explore.add_argument("dir", help="results directory")
    explore.add_argument("--out", metavar="SITE", help="folder of the site (default DIR/explore)")
    explore.add_argument("--baseline", metavar="A", help="results directory to compare with (A: before, DIR: after)")
    explore.add_argument("--threshold", type=fraction, default=0.05,
                         help="relative change flagged in the comparison (default 0.05)")
    explore.set_defaults(func=_cmd_explore)
    perf = sub.add_parser("perf", help="time each method's step against its lean floor, in one process")
    perf.add_argument("scenes", nargs="*", help="scene names (default: paper-timing panda-spheres)")
    perf.add_argument("--methods", nargs="+", metavar="NAME", help="methods to time (default: the built-in ones)")
    perf.add_argument("--rounds", type=bounded_int(1, MAX_ROUNDS), default=20,
                      help="interleaved timed passes (default 20)")
    perf.add_argument("--json", metavar="FILE", help="also write every figure as JSON")
    perf.add_argument("--pair-scaling", action="store_true",
                      help="also measure the cost per robot-obstacle pair (Panda with 8 and 32 spheres)")
    perf.set_defaults(func=_cmd_perf)
    cmp = sub.add_parser("compare", help="compare two results stores cell by cell, or two methods of one store "
                                         "(--methods A B) paired per scene and repeat")
    cmp.add_argument("a", help="results directory A (before), or the store of --methods")
    cmp.add_argument("b", nargs="?", help="results directory B (after); none with --methods")
    cmp.add_argument("--methods", nargs=2, metavar=("A", "B"),
                     help="two methods (or labels as the report prints them) of one store: B against A")
    cmp.add_argument("--threshold", type=fraction, default=0.05, help="relative change flagged (default 0.05)")
    cmp.add_argument("--timing", action="store_true", help="also compare timing metrics")
    cmp.add_argument("--csv", metavar="FILE", help="write every change to a CSV file")
    cmp.add_argument("--fail-on-regression", action="store_true", help="exit 1 if a regression is flagged")
    cmp.set_defaults(func=_cmd_compare)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except RedbenchError as exc:
        print(f"redbench: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader closed the pipe (`redbench compare A B | head -1`): not an error here
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a program killed by the closed pipe
    except sqlite3.DatabaseError as exc:  # a store damaged under a reader
        print(f"redbench: error: the results store cannot be read: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path given on the command line: missing, a directory, not writable
        where = f" {exc.filename}" if exc.filename else ""
        print(f"redbench: error: cannot use{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
