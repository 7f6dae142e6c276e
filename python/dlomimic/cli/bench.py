"""`dlomimic bench NAME`: run one benchmark of `dlomimic.benchmarks` and print its figures."""
from __future__ import annotations

import argparse

from ..benchmarks import BENCHMARKS, DEFAULT_DEMO
from ..execution.options import CONDITIONS, PERCEPTIONS
from ..strict_json import json_text


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="measure the speed of the core and the simulation")
    parser.add_argument("target", choices=sorted([*BENCHMARKS, "remote"]), help="what to measure")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    execution = parser.add_argument_group("execution", "options of `bench execution` (and `bench remote`)")
    execution.add_argument("--demo", help=f"demonstration to execute (default {DEFAULT_DEMO}, recorded "
                                          "with seed 0 if missing; bench remote: its whole task, default "
                                          "a grasp and lift on the default scene)")
    execution.add_argument("--condition", default="normal", choices=CONDITIONS)
    execution.add_argument("--seed", type=int, default=0, help="perturbation seed (default 0)")
    execution.add_argument("--perception", default="vision", choices=PERCEPTIONS)
    execution.add_argument("--compare", metavar="REV",
                           help="also time the build of git revision REV, interleaved in the same run")
    execution.add_argument("--repeats", type=int, default=2,
                           help="executions per build in --compare (default 2)")
    execution.add_argument("--record", action="store_true",
                           help="record every execution (to a temporary file), as execute --record does")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.target == "remote":
        from ..remote.bench import remote_figures

        figures = remote_figures(args.demo)
    elif args.target == "execution":
        figures = BENCHMARKS["execution"](args.demo, args.condition, args.seed, args.perception,
                                          compare=args.compare, repeats=args.repeats, record=args.record)
    else:
        figures = BENCHMARKS[args.target]()
    if args.json:
        print(json_text(figures, indent=2))
    else:
        flat = _flatten(figures)
        width = max(map(len, flat))
        for key, value in flat.items():
            print(f"{key:<{width}}  {value:.4g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0


def _flatten(figures: dict, prefix: str = "") -> dict:
    """Nested figures as one level of dotted keys, for the text output."""
    flat = {}
    for key, value in figures.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat
