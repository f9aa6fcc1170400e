"""The ``redbench`` command."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bench.errors import RedbenchError


def _cmd_scenes(args: argparse.Namespace) -> int:
    from bench.scene import read_scene, scene_names

    for name in scene_names():
        scene = read_scene(name)
        print(f"{name:<20} {scene.robot:<20} {scene.description}")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from bench.problem import load_problem
    from bench.show import describe, plot_scene

    problem = load_problem(args.scene)
    print(describe(problem))
    if args.plot:
        plot_scene(problem, Path(args.plot))
        print(f"plot       {args.plot}")
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    if args.what == "scenes":
        return _cmd_scenes(args)
    from bench.registry import discover, load_plugin_file

    methods, unavailable = discover()
    for plugin in args.plugin or []:
        methods.update(load_plugin_file(plugin))
    for name in sorted(set(methods) | set(unavailable)):
        if name in unavailable:
            print(f"{name}  (cannot load: {unavailable[name]})")
            continue
        cls = methods[name]
        print(f"{name}: {cls.summary}")
        for param in cls.params:
            print(f"    {param.describe()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="redbench", description="Benchmark redundancy-resolution methods.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("scenes", help="list the scenes").set_defaults(func=_cmd_scenes)
    lister = sub.add_parser("list", help="list methods (with parameters) or scenes")
    lister.add_argument("what", choices=("methods", "scenes"))
    lister.add_argument("--plugin", action="append", metavar="FILE.py", help="also load methods from this file")
    lister.set_defaults(func=_cmd_list)
    show = sub.add_parser("show", help="describe a scene (robot, q0, obstacles, path, d_min)")
    show.add_argument("scene", help="scene name or path to a scene TOML file")
    show.add_argument("--plot", metavar="FILE.png", help="draw the robot at q0, the obstacles and the path")
    show.set_defaults(func=_cmd_show)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except RedbenchError as exc:
        print(f"redbench: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
