"""`dlomimic run`: the main job (`dlomimic.main_job.main_job`)."""
from __future__ import annotations

import argparse

from ..execution.options import CONDITIONS
from ..main_job import format_summary, main_job
from ..simulation.scene import LAYOUTS
from .values import distinct_names, seed as seed_value


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("run", help="the main job: demonstrate, extract the plan, execute per "
                                   "condition, print Table II, save Fig. 6")
    parser.add_argument("--out", default="out", help="output directory (default out/)")
    parser.add_argument("--seed", type=seed_value, default=0, help="perturbation seed, 0..2^63-1 (default 0)")
    parser.add_argument("--demo", help="use this demonstration instead of recording one")
    parser.add_argument("--demo-seed", type=seed_value, default=0, help="virtual operator seed (default 0)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the recordings of an earlier run in --out")
    parser.add_argument("--perception", choices=("vision", "oracle"), default="vision",
                        help="grasp localisation: head camera (default) or the simulator's truth")
    parser.add_argument("--layout", choices=LAYOUTS, default=LAYOUTS[0],
                        help="testbed layout of the recorded demonstration: offset (default: each constraint "
                        "needs its own insertion) or inline (both on one line); a --demo file keeps its own")
    parser.add_argument("--conditions", type=_conditions, default=list(CONDITIONS), metavar="C1,C2",
                        help="comma-separated Table I conditions to execute (default zero,normal,high)")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes for the executions (default: one per condition, at most the "
                        "cores; 1: one after the other in this process)")
    parser.set_defaults(func=_run)


def _conditions(text: str) -> list[str]:
    return distinct_names(text, CONDITIONS, "conditions")


def _run(args: argparse.Namespace) -> int:
    import sys

    from .._core import Error
    from .progress import JobBars

    bars = JobBars()
    try:
        summary = main_job(args.out, args.seed, args.demo, args.demo_seed, conditions=args.conditions,
                           perception=args.perception, overwrite=args.overwrite, layout=args.layout,
                           workers=args.workers, hook=bars)
    except Error as error:
        bars.close()
        print(f"dlomimic run: {error}", file=sys.stderr)
        return 2
    finally:
        bars.close()
    print(format_summary(summary))
    return 0
