"""`dlomimic experiment {table2,robustness,robustness-plot,tolerance,tolerance-report,generalize,generalize-report,tune,tune-judge,sweep,fig6,fig7,benchmark}`
(`dlomimic.experiments`)."""
from __future__ import annotations

import argparse
from pathlib import Path

from .._core import ParameterError
from ..execution.options import CONDITIONS, PASSIVITY_MODES, PERCEPTIONS
from ..experiments.trials import TABLE2_CONDITIONS, load_trial_function, run_execution_trial
from ..execution.perturbation import ERROR_DIRECTIONS
from ..strict_json import json_text
from . import generalize, tune
from .options import add_executor_arguments, add_trial_arguments, trial_options
from .text import check_parameter_name, parse_grid, resolve_overrides, scaled_value
from .values import distinct_names, positive_int, seed

__all__ = ["add_parser"]


def _floats(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _worker_counts(text: str) -> list[int]:
    return [positive_int(v.strip()) for v in text.split(",") if v.strip()]


def _conditions(text: str) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    bad = [n for n in names if n not in TABLE2_CONDITIONS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"conditions must be among {','.join(TABLE2_CONDITIONS)}; got {text!r}")
    return names


def _common(parser: argparse.ArgumentParser, out: str, trials: int) -> None:
    parser.add_argument("--demo", required=True, help="demonstration HDF5 file (dlomimic demo record)")
    parser.add_argument("--trials", type=positive_int, default=trials, help=f"trials per condition / point (default {trials})")
    parser.add_argument("--seed", type=seed, default=0, help="first seed; trial i uses seed + i (default 0)")
    parser.add_argument("--out", default=out, help=f"output directory (default {out})")
    add_executor_arguments(parser)
    add_trial_arguments(parser)


def _directions(text: str) -> list[str]:
    return distinct_names(text, ERROR_DIRECTIONS, "directions")


def _tolerance_design(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--grid", default=None, metavar="R0,R1,...|START:STOP:STEP",
                        help="grid of base errors [m] the bisection runs on (default 0:0.08:0.005)")
    parser.add_argument("--directions", type=_directions, default=["x+", "x-"],
                        help="comma-separated error directions, each its own units (default x+,x-: across the "
                             "walls, towards and away from the testbed)")


def _passivity_modes(text: str) -> list[str]:
    names = [v.strip() for v in text.split(",") if v.strip()]
    if not names or any(n not in PASSIVITY_MODES for n in names):
        raise argparse.ArgumentTypeError(f"passivity modes must be among {','.join(PASSIVITY_MODES)}; got {text!r}")
    return names


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("experiment", help="Table II, robustness study, parameter sweeps, figures")
    commands = parser.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    commands.required = True

    table2 = commands.add_parser("table2", help="N paired trials per condition (zero, normal, high, replay)")
    _common(table2, "results/table2", 20)
    table2.add_argument("--conditions", type=_conditions, default=list(TABLE2_CONDITIONS))
    table2.set_defaults(func=_run_table2)

    robustness = commands.add_parser("robustness", help="success against the base positioning error")
    _common(robustness, "results/robustness", 10)
    robustness.add_argument("--conditions", type=_conditions, default=list(TABLE2_CONDITIONS))
    robustness.add_argument("--magnitudes", type=_floats, default=None,
                            help="comma-separated magnitudes [m] (default 0,0.005,...,0.03)")
    robustness.add_argument("--direction", choices=ERROR_DIRECTIONS, default="radial",
                            help="heading of the base error: radial (random heading, exact magnitude; default), "
                                 "x (across the constraint walls, random sign), x+ / x- (across them, towards / away "
                                 "from the testbed), y (along the tube), box (the paper's U(-r, r))")
    robustness.set_defaults(func=_run_robustness)

    redraw = commands.add_parser("robustness-plot", help="redraw robustness.png from a robustness.csv "
                                 "(e.g. docs/results/robustness_x.csv) without re-running the trials")
    redraw.add_argument("csv", help="robustness.csv written by `dlomimic experiment robustness`")
    redraw.add_argument("--direction", choices=ERROR_DIRECTIONS, default="radial",
                        help="the study's --direction (the x axis label; default radial)")
    redraw.add_argument("--out", required=True, metavar="OUT.png", help="the figure to write")
    redraw.set_defaults(func=_run_robustness_plot)

    tolerance = commands.add_parser("tolerance", help="per condition, seed and sign the largest base error that "
                                    "still inserts both constraints, by bisection on a grid")
    _common(tolerance, "results/tolerance", 20)
    tolerance.add_argument("--conditions", type=_conditions, default=list(TABLE2_CONDITIONS))
    tolerance.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                           help="override an admittance or time-warp parameter of every condition: a number or "
                                "x<factor> of its value in Table I's normal row (e.g. p_k=x5, p_tau=x0.5); "
                                "repeat for several")
    _tolerance_design(tolerance)
    tolerance.set_defaults(func=_run_tolerance)

    tolerance_report = commands.add_parser("tolerance-report", help="rewrite tolerance.md/.csv/.png from the trial "
                                           "lines of a tolerance study (no execution)")
    tolerance_report.add_argument("--out", required=True,
                                  help="directory holding trials.jsonl (the report files are written there)")
    tolerance_report.add_argument("--trials-file", action="append", default=None, metavar="TRIALS.jsonl",
                                  help="read these trial lines instead of OUT/trials.jsonl (e.g. committed ones; "
                                       "repeat for a study committed in parts)")
    tolerance_report.add_argument("--demo", default=None,
                                  help="only the trials of this demonstration (default: every one in the lines)")
    _tolerance_design(tolerance_report)
    tolerance_report.set_defaults(func=_run_tolerance_report)

    sweep = commands.add_parser("sweep", help="grid over admittance / time-warp parameters")
    _common(sweep, "results/sweep", 5)
    sweep.add_argument("--param", action="append", required=True, help="parameter name (repeat for a 2-D grid)")
    sweep.add_argument("--values", action="append", required=True,
                       help="comma-separated values for the preceding --param: numbers or x<factor>")
    sweep.add_argument("--condition", default="normal", choices=CONDITIONS)
    sweep.set_defaults(func=_run_sweep)

    fig6 = commands.add_parser("fig6", help="Fig. 6: grasping sequence and extracted states of the demonstration")
    fig6.add_argument("--demo", required=True)
    fig6.add_argument("--out", default="results/fig6")
    fig6.set_defaults(func=_run_fig6)

    fig7 = commands.add_parser("fig7", help="Fig. 7: first haptic primitive, normal beside zero")
    fig7.add_argument("--demo", required=True)
    fig7.add_argument("--seed", type=seed, default=0)
    fig7.add_argument("--out", default="results/fig7")
    fig7.add_argument("--conditions", type=_conditions, default=["normal", "zero"])
    fig7.add_argument("--perception", choices=PERCEPTIONS, default="vision")
    fig7.add_argument("--passivity", type=_passivity_modes, default=[None], metavar="MODES",
                      help="comma-separated off,tank: one column per condition and mode (default: off)")
    fig7.add_argument("--energy", action="store_true",
                      help="add the storage, the tank and the gain-variation power (docs/control.md)")
    fig7.set_defaults(func=_run_fig7)

    generalize.add_parsers(commands)
    tune.add_parsers(commands)

    bench = commands.add_parser("benchmark", help="trials per hour with 1 and 2 workers (prints figures)")
    _common(bench, "results/benchmark", 2)
    bench.add_argument("--worker-counts", type=_worker_counts, default=[1, 2])
    bench.add_argument("--condition", default="normal", choices=list(TABLE2_CONDITIONS))
    bench.set_defaults(func=_run_benchmark)


def _run_table2(args) -> int:
    from .progress import TrialBar
    from ..experiments.table2 import format_table2, run_table2

    with TrialBar("table2", enabled=not args.no_progress) as bar:
        summaries = run_table2(args.demo, args.out, trials=args.trials, workers=args.workers,
                               scheduler=args.scheduler, first_seed=args.seed, conditions=args.conditions,
                               trial_function=load_trial_function(args.trial_function), on_trial=bar,
                               options=trial_options(args))
    print(format_table2(summaries))
    print(f"wrote {Path(args.out) / 'table2.md'}, table2.csv, trials.jsonl")
    return 0


def _run_robustness(args) -> int:
    from .progress import TrialBar
    from ..experiments.robustness import DEFAULT_MAGNITUDES, run_robustness

    with TrialBar("robustness", enabled=not args.no_progress) as bar:
        summaries = run_robustness(args.demo, args.out, magnitudes=args.magnitudes or DEFAULT_MAGNITUDES,
                                   conditions=args.conditions, trials=args.trials, workers=args.workers,
                                   scheduler=args.scheduler, first_seed=args.seed,
                                   trial_function=load_trial_function(args.trial_function), on_trial=bar,
                                   direction=args.direction, options=trial_options(args))
    for (condition, magnitude), s in summaries.items():
        print(f"{condition:>7} {magnitude * 1000:5.1f} mm  c1 {s.constraint_1}  c2 {s.constraint_2}")
    print(f"wrote {Path(args.out) / 'robustness.png'}, robustness.md, robustness.csv, trials.jsonl")
    return 0


def _run_robustness_plot(args) -> int:
    from ..experiments.robustness import read_robustness_csv
    from ..figures import plot_robustness

    plot_robustness(read_robustness_csv(args.csv), args.out, direction=args.direction)
    print(f"wrote {args.out}")
    return 0


def _run_tolerance(args) -> int:
    from .progress import TrialBar
    from ..experiments.bisection import DEFAULT_GRID
    from ..experiments.tolerance import run_tolerance
    from ..experiments.trials import split_overrides

    grid = parse_grid(args.grid) if args.grid else DEFAULT_GRID
    options = trial_options(args, **split_overrides(_param_items(args.param)))
    with TrialBar("tolerance", unit="probe", enabled=not args.no_progress) as bar:
        report = run_tolerance(args.demo, args.out, grid=grid, directions=args.directions,
                               conditions=args.conditions, trials=args.trials, first_seed=args.seed,
                               workers=args.workers, scheduler=args.scheduler,
                               trial_function=load_trial_function(args.trial_function), on_trial=bar,
                               options=options)
    _print_tolerances(report)
    print(f"wrote {Path(args.out) / 'tolerance.md'}, tolerance.csv, tolerance_curves.csv, tolerance.png, trials.jsonl")
    return 0


def _param_items(items: list[str]) -> dict[str, float]:
    """--param NAME=VALUE items as {name: value} ("x<factor>": of Table I's normal row, one value
    for every condition); a malformed item, an unknown name or a repeat is a ParameterError."""
    pairs = []
    for item in items:
        name, sep, value = item.partition("=")
        if not sep:
            raise ParameterError(f"--param expects NAME=VALUE (e.g. p_k=x5); got {item!r}")
        pairs.append((name.strip(), value))
    return resolve_overrides(pairs)


def _run_tolerance_report(args) -> int:
    from ..experiments.bisection import DEFAULT_GRID
    from ..experiments.tolerance_files import read_tolerance_report, write_tolerance_files
    from ..experiments.trials import demo_digest

    grid = parse_grid(args.grid) if args.grid else DEFAULT_GRID
    report = read_tolerance_report(args.trials_file or args.out, grid, args.directions,
                                   demo_digest(args.demo) if args.demo else None)
    write_tolerance_files(report, args.out)
    _print_tolerances(report)
    print(f"wrote {Path(args.out) / 'tolerance.md'}, tolerance.csv, tolerance_curves.csv, tolerance.png")
    return 0


def _print_tolerances(report) -> None:
    for variant in report.variants:
        for direction in report.directions:
            s = report.summary(variant, direction)
            if s.units + s.incomplete == 0:
                continue
            median = ("-" if s.units == 0 else f"< {report.grid[0] * 1000:g} mm" if s.median_m < report.grid[0]
                      else f"{s.median_m * 1000:g} mm")
            print(f"{s.label:>24} {direction:>3}  {s.units} units, median tolerance {median}, {s.incomplete} incomplete")
    for index, directions in report.one_point_errors():
        for row in report.at_error(index, directions):
            print(f"{row['label']:>24} at {report.grid[index] * 1000:g} mm ({','.join(directions)}): {row['rate']}")


def _run_sweep(args) -> int:
    from .progress import TrialBar
    from ..experiments.sweep import run_sweep
    from ..experiments.trials import base_value

    for name in args.param:  # before its values are read against the name
        check_parameter_name(name)

    if len(args.param) != len(args.values):
        raise ParameterError(f"every --param needs one --values; got {len(args.param)} --param and "
                             f"{len(args.values)} --values")
    parameters = [(p, [scaled_value(p, v, base_value(p, args.condition)) for v in values.split(",") if v.strip()])
                  for p, values in zip(args.param, args.values)]
    with TrialBar("sweep", enabled=not args.no_progress) as bar:
        _, _, summaries = run_sweep(args.demo, args.out, parameters, condition=args.condition, trials=args.trials,
                                    workers=args.workers, scheduler=args.scheduler, first_seed=args.seed,
                                    trial_function=load_trial_function(args.trial_function), on_trial=bar,
                                    options=trial_options(args))
    for s in summaries.values():
        print(f"{s.label:<32} both {s.success}  time {s.time_mean_s:.1f} s")
    print(f"wrote {Path(args.out) / 'sweep.png'}, sweep.csv, trials.jsonl")
    return 0


def _run_fig6(args) -> int:
    from ..recording.demonstration import Demonstration
    from ..plan import extract_plan
    from ..figures import plot_plan

    demo = Demonstration.load(args.demo)
    plan = extract_plan(demo)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plot_plan(demo, plan.segments, out / "fig6.png")
    print(f"states: {', '.join(plan.states())}")
    print(f"wrote {out / 'fig6.png'}")
    return 0


def _run_fig7(args) -> int:
    from ..execution.options import ControlOptions, RunOptions
    from ..experiments.trials import TrialOptions, TrialSpec
    from ..figures import plot_fig7

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records = {}
    for condition in args.conditions:
        for passivity in args.passivity:
            tank = passivity == "tank"
            record = out / f"execution_{condition}_seed{args.seed}{'_tank' if tank else ''}.h5"
            if not record.exists():  # the recording is renamed into place only when complete
                options = TrialOptions(control=ControlOptions(passivity=passivity),
                                       run=RunOptions(perception=args.perception))
                result = run_execution_trial(TrialSpec(demo=str(args.demo), condition=condition, seed=args.seed,
                                                       record=str(record), options=options))
                print(f"{condition} {passivity or 'off'}: {json_text(result)}")
            label = f"{condition}, {passivity}" if len(args.passivity) > 1 or tank else condition
            records[label] = record
    plot_fig7(records, out / "fig7.png", demo=args.demo, energy=args.energy)
    print(f"wrote {out / 'fig7.png'}")
    return 0


def _run_benchmark(args) -> int:
    from ..benchmarks import measure_throughput

    figures = measure_throughput(args.demo, args.out, trials=args.trials, worker_counts=args.worker_counts,
                                 condition=args.condition, first_seed=args.seed,
                                 trial_function=load_trial_function(args.trial_function),
                                 options=trial_options(args))
    print(json_text(figures, indent=2))
    return 0
