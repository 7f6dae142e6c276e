"""The tuned gains at the generalization study's hardest points (docs/experiments.md, "Tuning the
gains"): does the search's best setting, found on the demonstrated tube at 30 mm, also rescue the
tubes and clips where the hand-picked setting fails?

- **The points** (`hardest_points`): the fixed points of the generalization study where its best
  variant (normal, registered, p_tau x2) inserts both constraints least often in the study's lines
  (ties: the study's order of the points), unless given.
- **The units**: the study's own (seeds first_seed.., the paper's 1 cm base error, box, the
  study's vision axis), so that the tuned setting's trials pair with the study's lines of the best
  variant and the replay at the same point and seed.
- **The tuned setting**: the study's best trial (`study.json`), registered like every setting of the
  search (`dlomimic.experiments.tune.tuned_control`).

The tuned trials go to `out`/hardest_trials.jsonl, the comparison to `out`/hardest.md
(`format_hardest`: Wilson intervals, exact McNemar of the tuned setting against each other setting
on the seeds both have). The study's lines are only read (a running study may be appending).
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Any, Mapping, Sequence

from .._core import ParameterError
from .cache import TrialCache
from .executors import TrialProgress, run_trials
from .failures import failure_location, step_names, succeeded
from .generalize import DEFAULT_AXIS, PROPERTIES, GeneralizeReport, generalize_report, setting_spec, variant_spec
from .stats import RateSummary, mcnemar_exact
from .trials import TrialFunction, TrialSpec, demo_digest, run_execution_trial
from .tune import best_trial, tuned_control

__all__ = ["HARDEST_COUNT", "COMPARED", "hardest_points", "study_points", "hardest_specs", "judge_hardest",
           "format_hardest"]

#: How many of the study's fixed points the tuned setting is run at.
HARDEST_COUNT = 2
#: The generalization study's variants the tuned setting is compared with at each point.
COMPARED = ("best", "replay")


def hardest_points(report: GeneralizeReport, count: int = HARDEST_COUNT, variant: str = "best"
                   ) -> list[tuple[str, float]]:
    """(field, absolute value) of the `count` fixed points where `variant` inserted least often in
    `report`'s lines (ties: the study's order); a study with fewer observed points is a
    ParameterError."""
    rows = [row for row in report.rows if row.variant == variant]
    if len(rows) < count:
        raise ParameterError(
            f"the generalization study's lines of demonstration {report.info['demo_sha256'][:8]}... on the "
            f"{report.info['vision axis']} axis have {len(rows)} fixed points of {variant!r}; {count} are needed to "
            "choose the hardest (run `dlomimic experiment generalize`, or name the points)")
    ranked = sorted(rows, key=lambda row: row.rate.rate)  # stable: the study's order on ties
    return [(row.field, row.value) for row in ranked[:count]]


def _check_points(points: Sequence[tuple[str, float]]) -> list[tuple[str, float]]:
    points = [(str(field), float(f"{float(value):.6g}")) for field, value in points]  # the study's key numbers
    unknown = [field for field, _ in points if field not in PROPERTIES]
    if not points or unknown:
        raise ParameterError(f"points must be (field, absolute value) pairs of the study's properties "
                             f"({', '.join(PROPERTIES)}); got {points}")
    if len(set(points)) != len(points):
        raise ParameterError(f"points must be distinct (after rounding to the study's 6 digits); got {points}")
    return points


def study_points(demo: str | Path, generalize_out: str | Path, points: Sequence[tuple[str, float]] | None = None, *,
                 demo_sha256: str | None = None, vision_axis: str = DEFAULT_AXIS
                 ) -> tuple[list[tuple[str, float]], GeneralizeReport, list[Mapping[str, Any]]]:
    """(the points, the study's report, its lines): `points` checked, or the hardest of the lines
    in `generalize_out`/trials.jsonl (read only: a run may still be appending). Cheap, so that a
    command can check its input before it executes anything."""
    from ..recording.demonstration import Demonstration

    lines = Path(generalize_out) / "trials.jsonl"
    if not lines.exists():
        raise ParameterError(f"{lines} does not exist: the generalization study's lines are needed "
                             "(dlomimic experiment generalize)")
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    records = list(TrialCache(lines, read_only=True).records.values())
    report = generalize_report(records, Demonstration.load(demo).scene, demo_sha256=sha, vision_axis=vision_axis)
    return (hardest_points(report) if points is None else _check_points(points)), report, records


def hardest_specs(demo: str | Path, demo_sha256: str, control: Mapping[str, Any], points: Sequence[tuple[str, float]],
                  seeds: Sequence[int], vision_axis: str = DEFAULT_AXIS) -> list[TrialSpec]:
    """The tuned setting's trials (`control`) at `points` on `seeds`, seed-major."""
    return [setting_spec(demo, demo_sha256, "normal", control, seed, {field: value}, vision_axis)
            for seed in seeds for field, value in points]


def judge_hardest(demo: str | Path, study_json: str | Path, generalize_out: str | Path, out: str | Path, *,
                  points: Sequence[tuple[str, float]] | None = None, trials: int = 10, first_seed: int = 0,
                  workers: int = 1, scheduler: str | None = None, trial_function: TrialFunction = run_execution_trial,
                  on_trial: TrialProgress | None = None, demo_sha256: str | None = None,
                  vision_axis: str = DEFAULT_AXIS) -> str:
    """Run (or resume) the tuned setting of `study_json` at `points` (default: `hardest_points` of
    the lines in `generalize_out`/trials.jsonl) on seeds first_seed..+trials; writes
    `out`/hardest_trials.jsonl and `out`/hardest.md and returns the Markdown."""
    for name, value, least in (("trials", trials, 1), ("first_seed", first_seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise ParameterError(f"{name} must be an int >= {least}; got {value!r}")
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    chosen = points is None
    points, report, records = study_points(demo, generalize_out, points, demo_sha256=sha, vision_axis=vision_axis)
    seeds = range(first_seed, first_seed + trials)
    tuned = run_trials(hardest_specs(demo, sha, tuned_control(study_json, sha), points, seeds, vision_axis),
                       trial_function, cache=Path(out) / "hardest_trials.jsonl", workers=workers, scheduler=scheduler,
                       on_trial=on_trial)
    text = format_hardest(records + tuned, report.scene, sha, study_json, points, seeds,
                          chosen_from=report if chosen else None, vision_axis=vision_axis)
    (Path(out) / "hardest.md").write_text(text)
    return text


def format_hardest(records: Sequence[Mapping[str, Any]], scene: Mapping[str, Any], demo_sha256: str,
                   study_json: str | Path, points: Sequence[tuple[str, float]], seeds: Sequence[int], *,
                   chosen_from: GeneralizeReport | None = None, vision_axis: str = DEFAULT_AXIS) -> str:
    """hardest.md from trial lines (the study's and the tuned setting's): per point, each setting's
    rate on the seeds it has, the exact McNemar of the tuned setting against the others on the
    seeds both have, and where the failures happen. `chosen_from`: the report the points were
    chosen from (`hardest_points`), whose best-variant rates the text then quotes."""
    by_key = {record["key"]: record["result"] for record in records}
    best = best_trial(study_json, demo_sha256)
    control = tuned_control(study_json, demo_sha256)
    names = step_names(by_key.values())
    described = ", ".join(f"{k} = {v:g}" for part in ("params", "time_warp") for k, v in control.get(part, {}).items())
    lines = ["# The tuned gains at the generalization study's hardest points", "",
             f"The study's best trial ({best['number']}: {described}; registered) on the generalization study's units: "
             f"seeds {seeds[0]}..{seeds[-1]} at the paper's 1 cm base error (box), the {vision_axis} axis, each point "
             "one field of the execution's scene. The best variant's and the replay's trials are the generalization "
             "study's lines of the same point and seed. Both constraints inserted; 95% Wilson intervals; exact "
             "McNemar on the seeds both settings have (b: only the tuned setting inserts, c: only the other).", ""]
    if chosen_from is not None:
        rates = {(row.field, row.value): str(row.rate) for row in chosen_from.rows if row.variant == "best"}
        lines += ["The points: the fixed points where the best variant inserted least often in the study's lines ("
                  + "; ".join(f"{field} = {PROPERTIES[field].label(value, scene)}: "
                              f"{rates.get((field, value), 'not in the lines')}" for field, value in points) + ").", ""]
    lines += ["| point | setting | both constraints | tuned vs it (b / c, p) | failures |", "|---|---|---|---|---|"]
    for field, value in points:
        overrides = {field: value}
        settings = {"tuned": {seed: setting_spec("", demo_sha256, "normal", control, seed, overrides, vision_axis)
                              for seed in seeds}}
        for variant in COMPARED:
            settings[variant] = {seed: variant_spec("", demo_sha256, variant, seed, overrides, vision_axis)
                                 for seed in seeds}
        got = {name: {seed: by_key[spec.key] for seed, spec in specs.items() if spec.key in by_key}
               for name, specs in settings.items()}
        label = f"{field} {PROPERTIES[field].label(value, scene)}"
        for name, results in got.items():
            if not results:
                lines.append(f"| {label} | {name} | no lines | | |")
                continue
            outcomes = {seed: succeeded(result) for seed, result in results.items()}
            test = ""
            paired = [seed for seed in outcomes if seed in got["tuned"]]
            if name != "tuned" and paired:
                b, c, p = mcnemar_exact([succeeded(got["tuned"][s]) for s in paired], [outcomes[s] for s in paired])
                test = f"{b} / {c}, p = {p:.3f} ({len(paired)} pairs)"
            failures = Counter(failure_location(result, names) for result in results.values() if not succeeded(result))
            where = "; ".join(f"{place} ({count})" for place, count in failures.most_common()) or "-"
            lines.append(f"| {label} | {name} | {RateSummary.of(list(outcomes.values()))} | {test} | {where} |")
    return "\n".join(lines) + "\n"
