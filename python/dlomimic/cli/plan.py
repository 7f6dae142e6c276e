"""`dlomimic plan DEMO.h5`: the extracted task plan (`dlomimic.extract_plan`), as text or JSON, and Fig. 6."""
from __future__ import annotations

import argparse

from .._core import SegmentationParams
from ..strict_json import json_text
from .values import non_negative_float


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("plan", help="extract the task plan (G/S/M/I segments) from a demonstration")
    parser.add_argument("demo", help="demonstration file (.h5)")
    parser.add_argument("--json", action="store_true",
                        help="print the segments as JSON: a list of {start, end, left, right}")
    parser.add_argument("--plot", metavar="OUT.png", help="draw the grasp sequence and the states (Fig. 6)")
    parser.add_argument("--min-duration", type=non_negative_float, default=SegmentationParams().min_duration,
                        help="debouncing/folding time [s] (default %(default)s)")
    parser.add_argument("--speed-threshold", type=non_negative_float, default=SegmentationParams().speed_threshold,
                        help="speed above which an arm moves [m/s] (default %(default)s)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..recording.demonstration import Demonstration
    from ..plan import extract_plan, segments_to_json

    demo = Demonstration.load(args.demo)
    params = SegmentationParams(min_duration=args.min_duration, speed_threshold=args.speed_threshold)
    plan = extract_plan(demo, params)
    if args.json:
        print(json_text(segments_to_json(plan.segments), indent=2))
    else:
        print(f"{args.demo}: {demo.duration:.3f} s, {len(plan.segments)} segments")
        for s in plan.segments:
            print(f"  {s.start:9.3f} s - {s.end:9.3f} s   {s.left}_l {s.right}_r")
    if args.plot:
        from ..figures import plot_plan

        plot_plan(demo, plan.segments, args.plot)
        if not args.json:
            print(f"plot: {args.plot}")
    return 0
