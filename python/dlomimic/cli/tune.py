"""`dlomimic experiment tune` (the gains searched by Optuna on training units,
`dlomimic.experiments.tune`) and `experiment tune-judge` (the best trial, the hand-picked p_tau x2
and the replay on the held-out units)."""
from __future__ import annotations

import sys
from pathlib import Path

from .._core import ParameterError
from .options import add_executor_arguments
from .values import positive_int, seed

__all__ = ["add_parsers"]


def add_parsers(commands) -> None:
    tune = commands.add_parser("tune", help="search the admittance and time-warp gains with Optuna (TPE, pruning, "
                               "SQLite storage) on the training units at 30 mm across the walls")
    tune.add_argument("--demo", required=True, help="demonstration HDF5 file (dlomimic demo record)")
    tune.add_argument("--out", default="results/tuning",
                      help="directory of the study (study.db, trials.jsonl, study.json; default results/tuning)")
    tune.add_argument("--budget", type=positive_int, default=40, help="Optuna trials to run in this call (default 40)")
    tune.add_argument("--max-executions", type=positive_int, default=300,
                      help="executions the whole study may cost (default 300)")
    tune.add_argument("--seed", type=seed, default=0, help="the TPE sampler's seed (default 0)")
    add_executor_arguments(tune)
    tune.set_defaults(func=_run)

    judge = commands.add_parser("tune-judge", help="the tuned gains, p_tau x2 and the replay on the held-out units "
                                "(seeds 10-29, both signs, 30 mm), with McNemar between them")
    judge.add_argument("--demo", required=True, help="the study's demonstration")
    judge.add_argument("--study", required=True, metavar="STUDY.json", help="study.json of `experiment tune`")
    judge.add_argument("--out", default="results/tuning", help="where heldout_trials.jsonl and heldout.md go")
    judge.add_argument("--generalize", metavar="DIR",
                       help="then run the tuned setting at the hardest fixed points of the generalization study "
                            "whose lines are in DIR (e.g. docs/results/generalize; its default, tube-refined axis): "
                            "hardest_trials.jsonl, hardest.md")
    judge.add_argument("--point", metavar="FIELD=VALUE", action="append", default=[],
                       help="with --generalize: a point to run instead of the hardest ones (a scene field and a "
                            "number or x<factor> of the demonstration's value, e.g. tube_friction=1.2); repeatable")
    judge.add_argument("--point-trials", type=positive_int,
                       help="with --generalize: units per point, seeds 0.. (default 10, the study's)")
    add_executor_arguments(judge)
    judge.set_defaults(func=_run_judge)


def _run(args) -> int:
    from tqdm import tqdm

    from ..experiments.trials import load_trial_function
    from ..experiments.tune import run_tuning

    with tqdm(total=args.budget, desc="tune", unit="trial", disable=args.no_progress, file=sys.stderr) as bar:
        def advance(study, trial) -> None:
            bar.update(1)
            if study.best_trials:
                bar.set_postfix(best=f"{study.best_value:.3f}", state=trial.state.name.lower())

        try:
            study = run_tuning(args.demo, args.out, budget=args.budget, max_executions=args.max_executions,
                               workers=args.workers, scheduler=args.scheduler, seed=args.seed,
                               trial_function=load_trial_function(args.trial_function), on_trial=advance)
        except KeyboardInterrupt:
            print(f"interrupted: the finished trials are kept in {Path(args.out) / 'study.db'} "
                  f"(study.json written); run again to continue", file=sys.stderr)
            return 130
    finished = [t for t in study.trials if t.state.name == "COMPLETE"]
    print(f"{len(study.trials)} trials ({len(finished)} complete, "
          f"{sum(t.state.name == 'PRUNED' for t in study.trials)} pruned)")
    if finished:
        print(f"best: trial {study.best_trial.number}, value {study.best_value:.3f}: "
              + ", ".join(f"{k} x{v:.3g}" for k, v in study.best_params.items()))
    print(f"wrote {Path(args.out) / 'study.json'}")
    return 0


def _run_judge(args) -> int:
    from ..experiments.trials import load_trial_function
    from ..experiments.tune import judge_heldout
    from ..experiments.tune_hardest import judge_hardest, study_points
    from .progress import TrialBar

    for flag, given in (("--point", args.point), ("--point-trials", args.point_trials is not None)):
        if given and not args.generalize:
            raise ParameterError(f"{flag} needs --generalize DIR (the study whose lines the points are compared with)")
    points = _points(args.point, args.demo) if args.point else None
    if args.generalize:
        study_points(args.demo, args.generalize, points)  # its lines and points are checked before anything runs
    trial_function = load_trial_function(args.trial_function)
    with TrialBar("held-out", enabled=not args.no_progress) as bar:
        text = judge_heldout(args.demo, args.study, args.out, workers=args.workers, scheduler=args.scheduler,
                             trial_function=trial_function, on_trial=bar)
    print(text)
    print(f"wrote {Path(args.out) / 'heldout.md'}, heldout_trials.jsonl")
    if args.generalize:
        with TrialBar("hardest points", enabled=not args.no_progress) as bar:
            text = judge_hardest(args.demo, args.study, args.generalize, args.out, points=points,
                                 trials=args.point_trials or 10, workers=args.workers, scheduler=args.scheduler,
                                 trial_function=trial_function, on_trial=bar)
        print(text)
        print(f"wrote {Path(args.out) / 'hardest.md'}, hardest_trials.jsonl")
    return 0


def _points(items, demo) -> list[tuple[str, float]]:
    """--point FIELD=VALUE items: a property of the generalization study and a number or
    x<factor> of the demonstration's value."""
    from ..experiments.generalize_properties import PROPERTIES
    from ..recording.demonstration import Demonstration
    from .text import scaled_value

    scene = Demonstration.load(demo).scene
    points = []
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or name not in PROPERTIES:
            raise ParameterError(f"--point expects FIELD=VALUE with FIELD one of {', '.join(PROPERTIES)} "
                                 f"(e.g. tube_friction=1.2 or tube_bending_stiffness=x10); got {item!r}")
        points.append((name, scaled_value(name, text, float(scene[name]))))
    return points
