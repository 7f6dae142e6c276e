"""The `dlomimic` command. Each subcommand lives in its own module with `add_parser(subparsers)`;
the parser it registers carries the function to run as `func(args) -> int`."""
from __future__ import annotations

import argparse
import importlib
import sys

# Subcommand modules, in the order `dlomimic --help` lists them.
_COMMANDS = ["dlomimic.bench", "dlomimic.scene", "dlomimic.view", "dlomimic.plan", "dlomimic.experiments.cli", "dlomimic.execution", "dlomimic.main_job", "dlomimic.demo_cli", "dlomimic.teleop"]


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="dlomimic",
        description="Teach a bimanual robot to manipulate a deformable linear object from one "
        "teleoperated demonstration.",
    )
    parser.add_argument("--version", action="version", version=f"dlomimic {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in _COMMANDS:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
