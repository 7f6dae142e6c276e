"""`dlomimic bench ...`: benchmarks that print figures (never asserted in tests)."""
from __future__ import annotations

import argparse
import json

# Benchmark name -> function(args) -> dict of figures; later issues add "sim".
_BENCHMARKS: dict = {}


def register(name: str):
    def wrap(func):
        _BENCHMARKS[name] = func
        return func

    return wrap


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("bench", help="measure the speed of the core and the simulation")
    parser.add_argument("target", choices=sorted(_BENCHMARKS) or ["core"], help="what to measure")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    figures = _BENCHMARKS[args.target](args)
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        width = max(map(len, figures))
        for key, value in figures.items():
            print(f"{key:<{width}}  {value:.4g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0
