"""`dlomimic robot serve --demo DEMO.h5 --address tcp://127.0.0.1:PORT`: the simulated robot of a
demonstration's scene, perturbed like `execute`, with its head camera, behind the robot protocol
(`dlomimic.remote`, docs/robots.md). A client runs the plan with `dlomimic.remote.RemoteRobot`."""
from __future__ import annotations

import logging
import sys

from .options import add_perturbation_arguments, perturbation_model
from .values import positive_seconds, seed as seed_value


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("robot", help="a robot in its own process, behind the robot protocol (ZeroMQ)")
    actions = parser.add_subparsers(dest="robot_command", metavar="ACTION")
    actions.required = True
    serve = actions.add_parser("serve", help="serve the simulated robot of a demonstration's scene")
    serve.add_argument("--demo", required=True, metavar="DEMO.h5", help="the demonstration whose scene is served")
    serve.add_argument("--address", required=True, metavar="tcp://HOST:PORT", help="the ZeroMQ endpoint to bind")
    serve.add_argument("--seed", type=seed_value, default=0, help="perturbation seed, 0..2^63-1 (default 0)")
    serve.add_argument("--hold-timeout", type=positive_seconds, default=None, metavar="S",
                       help="the watchdog: hold both arms and end the session when no STEP arrives within S "
                            "seconds (default 0.5)")
    add_perturbation_arguments(serve)
    serve.set_defaults(func=_serve)


def _serve(args) -> int:
    from ..recording.demonstration import Demonstration
    from ..remote.simulation import simulated_server

    logging.basicConfig(level=logging.WARNING, format="dlomimic robot serve: %(message)s", stream=sys.stderr)
    demo = Demonstration.load(args.demo)
    server, drawn = simulated_server(demo, args.address, perturbation=perturbation_model(args), seed=args.seed,
                                     hold_timeout_s=args.hold_timeout)
    print(f"serving the simulated robot of {args.demo} at {server.address} (protocol version "
          f"{server_version()}; perturbation seed {drawn.seed}: dx = {drawn.dx * 1000:+.2f} mm, dy = "
          f"{drawn.dy * 1000:+.2f} mm, dyaw = {drawn.dyaw * 1000:+.3f} mrad; hold timeout "
          f"{server.hold_timeout_s * 1000:.0f} ms)", flush=True)
    try:
        server.serve()
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
    print(f"stopped after {server.sessions} session(s)", flush=True)
    return 0


def server_version() -> int:
    from ..remote.protocol import VERSION

    return VERSION
