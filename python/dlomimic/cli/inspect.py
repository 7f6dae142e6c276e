"""`dlomimic inspect RECORDING.h5 [--json] [--plot OUT.png]`: what a demonstration or an execution
recording holds (`dlomimic.inspect_recording`)."""
from __future__ import annotations

import argparse

from ..strict_json import json_text


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "inspect", help="summarise a recording: duration, grasp events, forces, constraints",
        description="Prints the duration, the grasp and release events per arm (from the grasp point "
        "streams), the peak force per arm and the constraints stored at the end of a demonstration or "
        "an execution recording (dlomimic execute --record); --plot draws the grasping sequence.")
    parser.add_argument("recording", help="demonstration or execution recording (.h5)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--plot", metavar="OUT.png", help="draw the grasped intervals per arm and |f|")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..recording.inspection import inspect_recording

    summary = inspect_recording(args.recording, plot=args.plot)
    if args.json:
        print(json_text(summary.to_dict(), indent=2))
    else:
        print(summary)
        if args.plot:
            print(f"plot: {args.plot}")
    return 0
