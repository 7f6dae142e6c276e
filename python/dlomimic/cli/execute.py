"""`dlomimic execute DEMO.h5`: one autonomous execution in the simulator (`dlomimic.execute`)."""
from __future__ import annotations

from ..execution.options import CONDITIONS
from ..strict_json import json_text
from .options import (add_control_arguments, add_perturbation_arguments, add_run_arguments, control_options,
                      perturbation_model, run_options)
from .values import positive_seconds, seed as seed_value


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("execute", help="execute a demonstration's plan autonomously in the simulator")
    parser.add_argument("demo", help="demonstration file (.h5)")
    parser.add_argument("--condition", choices=CONDITIONS, default="normal", help="Table I parameter set")
    parser.add_argument("--replay", action="store_true",
                        help="the baseline of Table II's replay row: each Manipulate commands the demonstrated "
                             "poses at the demonstrated speed (no admittance, no time warping); the rest of "
                             "the execution as with the admittance")
    parser.add_argument("--seed", type=seed_value, default=0, help="perturbation seed, 0..2^63-1 (default 0)")
    add_perturbation_arguments(parser)
    add_control_arguments(parser)
    parser.add_argument("--record", metavar="OUT.h5", help="record the execution (demonstration schema)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --record file")
    add_run_arguments(parser)
    parser.add_argument("--timeout", type=positive_seconds, default=None, metavar="S",
                        help="robot-time limit [s]: the execution stops there with reason 'timeout' (default "
                             "2.5 x the demonstration + 60 s)")
    parser.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                        help="change a field of the demonstration's scene for this execution only: a number or "
                             "x<factor> of the demonstration's value (e.g. tube_bending_stiffness=x4, wall_gap=0.045)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(func=_run)


def _run(args) -> int:
    from ..recording.demonstration import Demonstration
    from ..execution.simulated import execute
    from ..simulation.scene import execution_scene
    from .progress import SessionBar
    from .text import scene_overrides

    # Errors go to the command's one handler (cli/__init__.py): one line, exit status 2.
    demo, scene = args.demo, None
    if args.set:
        demo = Demonstration.load(args.demo)
        scene = execution_scene(demo.scene, scene_overrides(args.set, demo.scene))
    hooks = [] if args.json else [SessionBar(f"execute {'replay' if args.replay else args.condition}")]
    result = execute(demo, args.condition, args.seed, scene=scene, perturbation=perturbation_model(args),
                     control=control_options(args, replay=args.replay),
                     run=run_options(args, record=args.record, overwrite=args.overwrite, timeout=args.timeout),
                     hooks=hooks)
    if args.json:
        out = {k: v for k, v in result.to_dict().items() if k != "grasps"}
        print(json_text(out, indent=2))
    else:
        p = result.perturbation
        print(f"condition {'replay' if args.replay else result.condition}, seed {result.seed}: perturbation dx = {p['dx'] * 1000:+.2f} mm, "
              f"dy = {p['dy'] * 1000:+.2f} mm, dyaw = {p['dyaw'] * 1000:+.3f} mrad")
        for i in (1, 2):
            first = getattr(result, f"constraint_{i}_time_s")
            how = ("never held the tube" if first is None else
                   f"first held at t = {first:.1f} s (state {getattr(result, f'constraint_{i}_step')})"
                   + (", lost again" if getattr(result, f"constraint_{i}_lost") else ", kept"))
            print(f"constraint_{i}: {getattr(result, f'constraint_{i}')}  ({how})")
        print(f"time_s: {result.time_s:.1f}  (wall {result.wall_time_s:.1f} s, stop: {result.reason.name}: "
              f"{result.message})")
        for line in force_lines(result):
            print(line)
    return 0


def force_lines(result) -> list[str]:
    """The force figures of a result as printed by `dlomimic execute` (docs/execution.md)."""
    def newton(value):
        return "-" if value is None else f"{value:.1f}"

    lines = ["peak |f| [N] G / S / M / I: " + ", ".join(
        f"{arm} " + " / ".join(newton(kinds.get(k)) for k in "GSMI") for arm, kinds in result.peak_force_by_kind.items())
        + f"; whole execution {newton(result.peak_force_total)}"]
    if result.internal_force_peak is not None:
        lines.append(f"internal force: {result.internal_force_peak:+.1f} N (+ pulling apart) at t = "
                     f"{result.internal_force_time_s:.2f} s in {result.internal_force_state} (state "
                     f"{result.internal_force_step})")
    if result.internal_force_offset_peak_m is not None:
        lines.append(f"internal-force band: the supporting arm yielded by up to "
                     f"{result.internal_force_offset_peak_m * 1000:.1f} mm along the tube")
    if result.reference_offset_m is not None:
        offset = ", ".join(f"{v * 1000:+.1f}" for v in result.reference_offset_m)
        lines.append(f"reference registration: the Manipulate references moved by ({offset}) mm")
    if result.safety_stop is not None:
        stop = result.safety_stop
        lines.append(f"safety stop: {stop['arm']} arm, {stop['force_n']:.1f} N at t = {stop['t_s']:.2f} s in "
                     f"{stop['state']} (state {stop['step']})")
    return lines
