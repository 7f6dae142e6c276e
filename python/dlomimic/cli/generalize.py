"""`dlomimic experiment generalize` (the generalization study: other tubes and clips than the
demonstrated ones, `dlomimic.experiments.generalize`) and `experiment generalize-report` (its
files redrawn from the trial lines, no execution)."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..execution.options import VISION_AXES
from .options import add_executor_arguments
from .values import distinct_names, positive_int, seed

__all__ = ["add_parsers"]


def _names(choices, what: str):
    return lambda text: distinct_names(text, choices, what)


def _design(parser: argparse.ArgumentParser) -> None:
    from ..experiments.generalize import BISECT_VARIANTS, PROPERTIES, VARIANTS

    parser.add_argument("--properties", type=_names(PROPERTIES, "properties"), default=list(PROPERTIES),
                        help=f"comma-separated scene fields to vary (default {','.join(PROPERTIES)})")
    parser.add_argument("--variants", type=_names(VARIANTS, "variants"), default=list(VARIANTS),
                        help=f"comma-separated variants at the fixed points (default {','.join(VARIANTS)}; best: "
                             "normal, registered, p_tau x2; settled: best with the settle phase; settled_height: and the height carry)")
    parser.add_argument("--bisect-variants", type=_names(VARIANTS, "variants"), default=list(BISECT_VARIANTS),
                        help=f"comma-separated variants whose range is bisected (default {','.join(BISECT_VARIANTS)})")
    parser.add_argument("--vision-axis", choices=VISION_AXES, default=VISION_AXES[0],
                        help="the vision's tube-axis estimate of the executions: tube (default) or marker")
    parser.add_argument("--points", type=positive_int, default=6,
                        help="grid values per side of a property's range for the bisection (default 6)")


def add_parsers(commands) -> None:
    study = commands.add_parser("generalize", help="how far one demonstration carries across the tube's stiffness, "
                                "mass, friction and the clips' gap (fixed points and bisections)")
    study.add_argument("--demo", required=True, help="demonstration HDF5 file (dlomimic demo record)")
    study.add_argument("--out", default="results/generalize", help="output directory (default results/generalize)")
    study.add_argument("--trials", type=positive_int, default=10, help="paired units per fixed point (default 10)")
    study.add_argument("--bisect-trials", type=positive_int, default=5, help="units per bisection (default 5)")
    study.add_argument("--seed", type=seed, default=0, help="first seed (default 0)")
    study.add_argument("--parts", type=_names(("fixed", "bisection"), "parts"), default=["fixed", "bisection"],
                       help="fixed (the fixed points), bisection, or both (default fixed,bisection, in that order)")
    add_executor_arguments(study)
    _design(study)
    study.set_defaults(func=_run)

    report = commands.add_parser("generalize-report", help="rewrite generalize.md/.csv/.png from a generalization "
                                 "study's trial lines (no execution)")
    report.add_argument("--demo", required=True, help="the study's demonstration (its scene and digest)")
    report.add_argument("--out", required=True, help="directory holding trials.jsonl (the files are written there)")
    _design(report)
    report.set_defaults(func=_run_report)


def _print(report, out) -> None:
    for row in report.rows:
        print(f"{row.field} {row.label}: {row.variant} {row.rate}")
    print(f"wrote {Path(out) / 'generalize.md'}, generalize.csv, generalize.png")


def _run(args) -> int:
    from ..experiments.generalize import run_generalize
    from ..experiments.trials import load_trial_function
    from .progress import TrialBar

    with TrialBar("generalize", enabled=not args.no_progress) as bar:
        report = run_generalize(args.demo, args.out, properties=args.properties, variants=args.variants,
                                trials=args.trials, first_seed=args.seed, bisect_variants=args.bisect_variants,
                                bisect_trials=args.bisect_trials, points=args.points, parts=args.parts,
                                workers=args.workers, scheduler=args.scheduler,
                                trial_function=load_trial_function(args.trial_function), on_trial=bar,
                                vision_axis=args.vision_axis)
    _print(report, args.out)
    return 0


def _run_report(args) -> int:
    from ..recording.demonstration import Demonstration
    from ..experiments.cache import TrialCache
    from ..experiments.generalize import generalize_report
    from ..experiments.trials import demo_digest

    report = generalize_report(TrialCache(Path(args.out) / "trials.jsonl", read_only=True).records.values(),
                               Demonstration.load(args.demo).scene, demo_sha256=demo_digest(args.demo),
                               properties=args.properties, variants=args.variants,
                               bisect_variants=args.bisect_variants, points=args.points, vision_axis=args.vision_axis)
    report.write(args.out)
    _print(report, args.out)
    return 0
