"""`dlomimic scene`: print the facts (`--json`) or the MJCF (`--xml`) of the simulated testbed
(parameters: `load_params`, then `dlomimic.simulation.scene.scene_params`)."""
from __future__ import annotations

import argparse
import json

from .._core import ParameterError
from ..simulation.scene import LAYOUTS, scene_params
from ..strict_json import json_text
from .text import parse_set


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("scene", help="print the simulated scene's facts or MJCF")
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--json", action="store_true", help="facts of the built model as JSON")
    what.add_argument("--xml", action="store_true", help="the MJCF text that is loaded")
    parser.add_argument("--layout", choices=LAYOUTS, default=None,
                        help="testbed layout of the constraints: offset (the default: each constraint needs its own insertion) or inline (both on one line)")
    parser.add_argument("--params", metavar="FILE", help="SceneParams as JSON (SceneParams.to_dict())")
    parser.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                        help="override one SceneParams field (value as JSON)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..simulation.simulator import Simulator, facts_to_dict, generate_mjcf

    params = load_params(args.params, args.set, args.layout)
    if args.xml:
        print(generate_mjcf(params), end="")
    else:
        facts = facts_to_dict(Simulator(params).facts())
        facts["params"] = params.to_dict()
        print(json_text(facts, indent=2))
    return 0


def load_params(params_file: str | None, overrides: list[str], layout: str | None = None):
    """SceneParams from defaults, an optional named layout, an optional JSON file (`--params`) and
    `--set field=value` overrides; `scene_params` checks every value (ParameterError names the field)."""
    fields = {}
    if params_file:
        with open(params_file) as f:
            try:
                loaded = json.load(f)
            except json.JSONDecodeError as e:
                raise ParameterError(f"--params {params_file}: not valid JSON: {e}") from None
        if not isinstance(loaded, dict):
            raise ParameterError(f"--params {params_file}: expected a JSON object of SceneParams fields, "
                                 f"got {type(loaded).__name__}")
        fields.update(loaded)
    fields.update(parse_set(overrides))
    return scene_params(fields, layout)
