"""`dlomimic demo [record]` (virtual-operator demonstration, `dlomimic.simulation.operator.record_demonstration`)
and `dlomimic replay demo.h5` (open-loop replay, `dlomimic.simulation.replay.replay_demonstration`)."""
from __future__ import annotations

import logging
import time

from ..simulation.scene import LAYOUTS
from ..strict_json import json_text
from .values import positive_seconds, seed


def add_parser(subparsers) -> None:
    demo = subparsers.add_parser(
        "demo", help="record a virtual-operator demonstration of the tube-mounting task",
        description="The built-in virtual operator performs the whole task through the bilateral "
        "teleoperation coupling (dlomimic.simulation.operator) and records it at 1 kHz into an HDF5 file.")
    demo.add_argument("action", nargs="?", choices=["record"], default="record",
                      help="what to do (only 'record')")
    demo.add_argument("--out", default="demo.h5", help="HDF5 file to write (default %(default)s); "
                      "written as OUT.partial.h5 and renamed when complete")
    demo.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    demo.add_argument("--seed", type=seed, default=0, help="operator seed, 0..2^63-1 (default %(default)s)")
    demo.add_argument("--layout", choices=LAYOUTS, default=LAYOUTS[0],
                      help="testbed layout of the constraints (docs/simulation.md): offset (default, each "
                      "constraint needs its own insertion) or inline (both on one line)")
    demo.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                      help="override one SceneParams field of the recorded scene (value as JSON), e.g. "
                      "tube_segments=20 for the discretisation study (docs/performance.md)")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.add_argument("--verbose", action="store_true", help="print the operator's actions (on stderr)")
    demo.set_defaults(func=run_demo)

    replay = subparsers.add_parser(
        "replay", help="replay a demonstration open loop on the simulated robot",
        description="Drives the simulated robot along the recorded poses and gripper commands "
        "(open loop, the baseline) in the recorded scene; reports the pose deviation from the "
        "recording and whether the constraints were reached.")
    replay.add_argument("path", help="demonstration HDF5 file")
    replay.add_argument("--json", action="store_true", help="print the report as JSON")
    replay.add_argument("--seconds", type=positive_seconds, default=None,
                        help="replay only the first SECONDS of the demonstration (default: all)")
    replay.add_argument("--quiet", action="store_true", help="no progress bar")
    replay.set_defaults(func=run_replay)


def run_demo(args) -> int:
    from tqdm import tqdm

    from ..recording.files import check_target
    from ..simulation.operator import demo_scene, record_demonstration
    from .text import parse_set

    overrides = parse_set(args.set)
    demo_scene(overrides=overrides)  # a bad --set is reported before anything is written
    check_target(args.out, args.overwrite)  # before the simulator starts
    bar = None if args.quiet else tqdm(desc="demonstration", unit="s sim", total=None,
                                       bar_format="{desc}: {n:.1f} s simulated [{elapsed} wall]")

    def progress(t: float) -> None:
        if bar is not None:
            bar.n = t
            bar.refresh()

    operator_log = logging.getLogger("dlomimic.simulation.operator")
    level = operator_log.level
    if args.verbose:
        operator_log.setLevel(logging.DEBUG)
    try:
        result = record_demonstration(args.out, seed=args.seed, progress=progress, overwrite=args.overwrite,
                                      layout=args.layout, scene_overrides=overrides)
    finally:
        operator_log.setLevel(level)
        if bar is not None:
            bar.close()
    print(f"demonstration: {result.path}")
    print(f"  duration      {result.duration:.1f} s ({result.samples} samples at 1 kHz)")
    print(f"  wall time     {result.wall_time:.1f} s ({result.duration / result.wall_time:.2f} x real time)")
    print(f"  file size     {result.file_size / 1e6:.1f} MB ({result.file_size / 1e6 / (result.duration / 60):.1f} MB/min)")
    print("  grasp events  " + ", ".join(f"{e.arm} {e.kind} {e.t:.1f} s" for e in result.events))
    print(f"  constraint 1  {'reached' if result.constraints[0] else 'NOT reached'}")
    print(f"  constraint 2  {'reached' if result.constraints[1] else 'NOT reached'}")
    return 0 if result.success else 1


def run_replay(args) -> int:
    from tqdm import tqdm

    from ..recording.demonstration import Demonstration
    from ..simulation.replay import replay_demonstration

    demo = Demonstration.load(args.path)  # a bad file is reported before the progress bar starts
    bar = None if args.quiet or args.json else tqdm(desc="replay", unit="s",
                                                     bar_format="{desc}: {n:.1f} s [{elapsed}]")

    def progress(t: float) -> None:
        if bar is not None:
            bar.n = t
            bar.refresh()

    start = time.perf_counter()
    try:
        report = replay_demonstration(args.path, progress, args.seconds, demo=demo)
    finally:
        if bar is not None:
            bar.close()
    report["wall_time"] = time.perf_counter() - start
    if args.json:
        print(json_text(report, indent=2))
    else:
        print(f"replay of {report['path']}: {report['duration']:.1f} s in {report['wall_time']:.1f} s wall")
        for arm, d in report["deviation"].items():
            print(f"  {arm:5s} position deviation from the recording: mean {d['mean'] * 1000:.1f} mm, "
                  f"max {d['max'] * 1000:.1f} mm")
        for i, ok in enumerate(report["constraints"]):
            print(f"  constraint {i + 1}  {'reached' if ok else 'NOT reached'}")
        if report["fault"]:
            print(f"  stopped early: {report['fault']}")
    return 0
