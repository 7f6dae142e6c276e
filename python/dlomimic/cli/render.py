"""`dlomimic render RECORDING.h5 --out clip.mp4 [--start T] [--end T] [--camera head|free] [--fps F]
[--width W --height H]` and `dlomimic render RECORDING.h5 --frame T --out still.png`: a video or a
still of a recorded demonstration or execution (`dlomimic.simulation.render`)."""
from __future__ import annotations

import argparse

from .values import finite_float, positive_float, positive_int


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser(
        "render", help="render a video or a still of a recording (from its simulator state)",
        description="Rebuilds the scene of a recorded demonstration or execution, puts it in each "
        "recorded simulator state (sim_state/, 25 Hz) and renders it offscreen, with a caption: the "
        "robot time, the combined state and the constraint flags. --out clip.mp4 writes a video "
        "(MPEG-4, mp4v); --frame T --out still.png one image.")
    parser.add_argument("recording", help="demonstration or execution recording (.h5) with sim_state/")
    parser.add_argument("--out", required=True, help="the video (.mp4) or, with --frame, the image (.png, .jpg)")
    parser.add_argument("--frame", type=finite_float, metavar="T", default=None,
                        help="write one still at robot time T [s] instead of a video")
    parser.add_argument("--start", type=finite_float, metavar="T", default=None,
                        help="robot time of the first frame [s] (default: the start)")
    parser.add_argument("--end", type=finite_float, metavar="T", default=None,
                        help="robot time of the last frame [s] (default: the end)")
    # Checked by the library (dlomimic.simulation.render.CAMERAS, which needs h5py: not loaded to parse).
    parser.add_argument("--camera", metavar="head|free", default="head",
                        help="head: the robot's head camera; free: a fixed overview (default %(default)s)")
    parser.add_argument("--fps", type=positive_float, default=None,
                        help="frames per second of robot time (default: the state rate, 25)")
    parser.add_argument("--width", type=positive_int, default=None, help="image width [px] (default: the scene's camera)")
    parser.add_argument("--height", type=positive_int, default=None, help="image height [px] (default: the scene's camera)")
    parser.add_argument("--no-caption", action="store_true", help="no time/state caption")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import ParameterError
    from ..simulation.render import render_clip, write_still
    from .progress import FrameBar

    options = {"camera": args.camera, "width": args.width, "height": args.height, "caption": not args.no_caption}
    if args.frame is not None:
        if args.start is not None or args.end is not None or args.fps is not None:
            raise ParameterError("render: --frame writes one still; --start, --end and --fps are for a video")
        out = write_still(args.recording, args.frame, args.out, **options)
        print(f"still at t = {args.frame:.3f} s ({args.camera} camera): {out}")
        return 0
    with FrameBar() as bar:
        clip = render_clip(args.recording, args.out, start=args.start, end=args.end, fps=args.fps,
                           progress=bar, **options)
    print(f"{clip.frames} frames at {clip.fps:g} fps, t = {clip.start:.3f} to {clip.end:.3f} s, "
          f"{clip.width}x{clip.height} ({clip.camera} camera): {clip.path}")
    return 0
