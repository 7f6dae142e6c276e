"""`dlomimic scene`: print the facts (`--json`) or the MJCF (`--xml`) of the simulated testbed.

Parameters start from the paper's defaults (`dlomimic.sim.SceneParams()`), then the named testbed
layout (`--layout offset|inline`, `dlomimic.sim.constraint_layout`), then a JSON file
(`--params FILE`, as written by `SceneParams.to_dict()`), then `--set field=value` overrides
(values parsed as JSON, e.g. `--set tube_segments=30`).
"""
from __future__ import annotations

import argparse
import json

#: The testbed layouts, `dlomimic.sim.CONSTRAINT_LAYOUTS` with the default first (spelled out so that
#: the commands' `--help` does not load the compiled module); a test keeps them equal.
LAYOUTS = ("offset", "inline")


def load_params(params_file: str | None, overrides: list[str], layout: str | None = None):
    """SceneParams from defaults, an optional named layout, an optional JSON file and `field=value`
    overrides."""
    from .sim import SceneParams, constraint_layout

    fields = {} if layout is None else {"constraints": constraint_layout(layout)}
    if params_file:
        with open(params_file) as f:
            fields.update(json.load(f))
    for item in overrides:
        key, sep, value = item.partition("=")
        if not sep:
            from . import ParameterError

            raise ParameterError(f"--set expects field=value, got '{item}'")
        try:
            fields[key] = json.loads(value)
        except json.JSONDecodeError:
            fields[key] = value
    return SceneParams.from_dict(fields)


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("scene", help="print the simulated scene's facts or MJCF")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--json", action="store_true", help="facts of the built model as JSON")
    what.add_argument("--xml", action="store_true", help="the MJCF text that is loaded")
    parser.add_argument("--layout", choices=LAYOUTS, default=None,
                        help="testbed layout of the constraints: offset (the default) or inline (before issue 14)")
    parser.add_argument("--params", metavar="FILE", help="SceneParams as JSON (SceneParams.to_dict())")
    parser.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                        help="override one SceneParams field (value as JSON)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .sim import Simulator, facts_to_dict, generate_mjcf

    params = load_params(args.params, args.set, args.layout)
    if args.xml:
        print(generate_mjcf(params), end="")
    else:
        facts = facts_to_dict(Simulator(params).facts())
        facts["params"] = params.to_dict()
        print(json.dumps(facts, indent=2))
    return 0
