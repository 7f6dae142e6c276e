"""`dlomimic teleop`: teleoperate the simulated robot from a window (`dlomimic.simulation.teleop.teleoperate`)."""
from __future__ import annotations

import argparse

from ..simulation.scene import LAYOUTS
from ..simulation.teleop import KEY_MAP, teleoperate
from .values import positive_int, positive_seconds


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "teleop", help="teleoperate the simulated robot from a window and record a demonstration",
        description="Drive the active arm in Cartesian space through the bilateral teleoperation "
        "coupling, see the measured forces as arrows, record to HDF5. Needs a display "
        "(`xvfb-run -a dlomimic teleop ...` without one).",
        epilog=KEY_MAP, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", choices=["keyboard", "spacemouse"], default="keyboard")
    parser.add_argument("--out", default=None, metavar="DEMO.h5", help="record to this HDF5 file")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    parser.add_argument("--seconds", type=positive_seconds, default=None,
                        help="close after this many wall-clock seconds (default: stay open)")
    parser.add_argument("--screenshot", default=None, metavar="OUT.png",
                        help="save the last frame as a PNG when the window closes")
    parser.add_argument("--width", type=positive_int, default=1200)
    parser.add_argument("--height", type=positive_int, default=800)
    parser.add_argument("--layout", choices=LAYOUTS, default=LAYOUTS[0],
                        help="testbed layout of the constraints: offset (default: each constraint needs its own insertion) or inline (both on one line)")
    parser.set_defaults(func=run)


def run(args) -> int:
    r = teleoperate(args.device, args.out, args.seconds, args.screenshot, args.width, args.height,
                    overwrite=args.overwrite, layout=args.layout)
    print(f"teleop: simulated {r['sim_time_s']:.2f} s in {r['wall_time_s']:.2f} s wall, "
          f"{r['samples']} samples" + (f" recorded to {r['out']}" if r["out"] else ""))
    if args.screenshot:
        print(f"screenshot: {args.screenshot}")
    return 0
