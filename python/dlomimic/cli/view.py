"""`dlomimic view`: the default scene in an interactive window (`dlomimic.simulation.view.view`)."""
from __future__ import annotations

import argparse

from ..simulation.view import view
from .values import positive_float, positive_int, positive_seconds


def add_parser(subparsers) -> None:
    from .._core import sim as _sim

    parser = subparsers.add_parser(
        "view",
        help="show the default scene in an interactive window (real-time simulation)",
        description="Opens a window with the default scene (the paper's testbed) and simulates it in "
        "real time. Needs a display (use `xvfb-run -a dlomimic view ...` without one).",
        epilog="window controls:\n" + _sim.VIEWER_CONTROLS,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--seconds", type=positive_seconds, default=None,
                        help="close the window after this many wall-clock seconds (default: stay open)")
    parser.add_argument("--screenshot", metavar="OUT.png", default=None,
                        help="save the last frame as a PNG when the window closes")
    parser.add_argument("--width", type=positive_int, default=1200, help="window width [px] (default %(default)s)")
    parser.add_argument("--height", type=positive_int, default=800, help="window height [px] (default %(default)s)")
    parser.add_argument("--camera", default=None,
                        help="start with this model camera (e.g. head) instead of the free camera")
    parser.add_argument("--fps", type=positive_float, default=60.0, help="frame rate [1/s] (default %(default)s)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    figures = view(args.seconds, args.screenshot, args.width, args.height, args.camera, args.fps)
    print(
        f"simulated {figures['sim_time_s']:.2f} s in {figures['wall_time_s']:.2f} s "
        f"(real-time factor {figures['real_time_factor']:.2f}, {figures['frames']} frames)"
    )
    if args.screenshot:
        print(f"screenshot: {args.screenshot}")
    return 0
