"""The execution options' flags, once for every command that runs executions (`dlomimic execute`,
`robot serve`, the experiments), and the option values they build: `perturbation_model`,
`control_options`, `run_options` and, for the experiments, `trial_options`.

A flag's default is the option's own default, so a command given no flag runs the paper's
execution, and a trial's key holds only the options given a value of their own.
"""
from __future__ import annotations

import argparse

from ..execution.options import CARRY_MODES, PASSIVITY_MODES, PERCEPTIONS, VISION_AXES, ControlOptions, RunOptions
from ..execution.perturbation import BASE_POSITION_ERROR, ERROR_DIRECTIONS, PerturbationModel
from ..simulation.sensors import SENSOR_PRESETS
from .values import force_band, non_negative_float, non_negative_int, positive_int

__all__ = ["add_executor_arguments", "add_perturbation_arguments", "add_camera_arguments", "add_control_arguments", "add_run_arguments",
           "add_trial_arguments", "perturbation_model", "control_options", "run_options", "trial_options"]


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """Where an experiment's trials run and how it shows them: --workers, --scheduler,
    --no-progress, --trial-function."""
    parser.add_argument("--workers", type=positive_int, default=1,
                        help="local worker processes (default 1; at most the cores and what memory allows)")
    parser.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on this Dask scheduler")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--trial-function", default=None, metavar="MODULE:FUNCTION",
                        help="advanced: another trial function with execute's contract (default: the simulation)")


def add_perturbation_arguments(parser: argparse.ArgumentParser) -> None:
    """The error model's flags (`execute`, `robot serve`); `perturbation_model(args)` reads them."""
    add_camera_arguments(parser)
    parser.add_argument("--no-perturbation", action="store_true", help="demonstration's base pose, no noise")
    parser.add_argument("--base-error", type=non_negative_float, default=None, metavar="M",
                        help=f"bound of the base position error [m] (default {BASE_POSITION_ERROR})")
    parser.add_argument("--error-direction", choices=ERROR_DIRECTIONS, default="box",
                        help="shape of the base error: box (the paper's, default), radial (exact magnitude), "
                             "x (across the constraint walls, random sign), x+ / x- (across them, the base moved "
                             "towards / away from the testbed) or y (along the tube)")


def add_camera_arguments(parser: argparse.ArgumentParser) -> None:
    """--depth-noise and --sensor: the head camera's faults (PerturbationModel.depth_noise, .sensor)."""
    parser.add_argument("--depth-noise", type=non_negative_float, default=None, metavar="M",
                        help="std of the head camera's Gaussian depth noise [m] (default 0.002)")
    parser.add_argument("--sensor", choices=sorted(SENSOR_PRESETS), default=None,
                        help="the head camera as a depth-sensor model (noise growing with distance, quantisation; "
                             "docs/simulation.md) instead of the Gaussian depth noise; not with --depth-noise")


def add_control_arguments(parser: argparse.ArgumentParser) -> None:
    """The controller's flags (ControlOptions); `control_options(args)` reads them."""
    parser.add_argument("--carry", choices=CARRY_MODES, default="relative",
                        help="grasp carry / support motion: the demonstrated displacement from where the arm "
                             "is (relative, default), to the demonstrated end position (absolute), or relative "
                             "in x, y and to the demonstrated end height (height)")
    parser.add_argument("--passivity", choices=PASSIVITY_MODES, default=None,
                        help="off (the paper's law, default) or tank (energy tank, docs/control.md)")
    parser.add_argument("--grasp-retries", type=non_negative_int, default=None, metavar="N",
                        help="re-grasp retries after a failed grasp verification: back off, look again, try "
                             "again, at most N times per grasp (default 0: the paper's single try)")
    parser.add_argument("--grasp-contact-force", type=non_negative_float, default=None, metavar="N",
                        help="force-limited grasp descent: close where the measured force first exceeds N "
                             "newtons (e.g. 15; default 0: off, the paper's descent to the grasp pose)")
    parser.add_argument("--internal-force-band", type=force_band, default=None, metavar="LO,HI",
                        help="internal-force regulation: while both hands hold the tube, the supporting arm "
                             "yields along the line between them so that the internal force stays in "
                             "[LO, HI] newtons (+ pulling apart; e.g. -10,10; default: off, the paper's "
                             "position-controlled support)")
    parser.add_argument("--register-references", action="store_const", const=True, default=None,
                        help="reference registration: move every Manipulate reference by the x, y offset the "
                             "first vision-based grasp measured (located - demonstrated grasp position; default: "
                             "off, the references as demonstrated)")
    parser.add_argument("--settle", action="store_const", const=True, default=None,
                        help="the settle phase: after each Manipulate's reference, integrate the remaining "
                             "position error into the wrench reference (at most 20 N more, 10 s, until within "
                             "5 mm of the demonstrated end pose; default: off, the paper's primitive)")


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The perception's flags (RunOptions.perception, .vision_axis)."""
    parser.add_argument("--perception", choices=PERCEPTIONS, default="vision",
                        help="grasp localisation: head camera (default) or the simulator's truth")
    parser.add_argument("--vision-axis", choices=VISION_AXES, default=VISION_AXES[0],
                        help="the vision's tube-axis estimate: tube (the tube-refined fit, robust to depth noise; "
                             "default) or marker (the marker's own points)")


def add_scene_argument(parser: argparse.ArgumentParser) -> None:
    """--set FIELD=VALUE: the executions' scene overrides (`dlomimic.cli.text.scene_overrides`)."""
    parser.add_argument("--set", metavar="FIELD=VALUE", action="append", default=[],
                        help="change a field of the demonstration's scene for the executions only: a number or "
                             "x<factor> of the demonstration's value (e.g. tube_bending_stiffness=x4, "
                             "wall_gap=0.045; in a trial's key under 'scene')")


def add_trial_arguments(parser: argparse.ArgumentParser) -> None:
    """Every execution option of an experiment's trials but the base error, which the studies set
    (`trial_options(args)` reads them)."""
    add_run_arguments(parser)
    add_camera_arguments(parser)
    add_control_arguments(parser)
    add_scene_argument(parser)


def _camera(args) -> dict:
    return {name: getattr(args, name) for name in ("depth_noise", "sensor") if getattr(args, name) is not None}


def perturbation_model(args) -> PerturbationModel:
    """The error model of `add_perturbation_arguments`' flags."""
    fields = _camera(args) | ({} if args.base_error is None else {"base_error": args.base_error})
    return PerturbationModel(enabled=not args.no_perturbation, direction=args.error_direction, **fields)


def control_options(args, **fields) -> ControlOptions:
    """The controller of `add_control_arguments`' flags (and `fields`, e.g. replay, params)."""
    return ControlOptions(carry=args.carry, passivity=args.passivity, grasp_retries=args.grasp_retries,
                          grasp_contact_force=args.grasp_contact_force, internal_force_band=args.internal_force_band,
                          register_references=args.register_references, settle=args.settle,
                          **fields)


def run_options(args, **fields) -> RunOptions:
    """The run of `add_run_arguments`' flags (and `fields`, e.g. record, timeout)."""
    return RunOptions(perception=args.perception, vision_axis=args.vision_axis, **fields)


def scene_overrides(args) -> dict[str, float]:
    """--set's items against the demonstration's scene (factors of its values), checked against
    the scene's bounds before anything runs; {} without --set."""
    if not args.set:
        return {}
    from ..recording.demonstration import Demonstration
    from ..simulation.scene import execution_scene
    from .text import scene_overrides as parse

    scene = Demonstration.load(args.demo).scene
    overrides = parse(args.set, scene)
    execution_scene(scene, overrides)  # the bounds, before any trial runs
    return overrides


def trial_options(args, params=None, time_warp=None):
    """The TrialOptions of `add_trial_arguments`' flags; params, time_warp: overrides by name."""
    from ..experiments.trials import TrialOptions

    return TrialOptions(perturbation=PerturbationModel(**_camera(args)),
                        control=control_options(args, params=params, time_warp=time_warp),
                        run=run_options(args), scene=scene_overrides(args))
