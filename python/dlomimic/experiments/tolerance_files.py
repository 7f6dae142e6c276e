"""The tolerance study's files and their reader: `format_tolerance` (tolerance.md, the report as
Markdown), `write_tolerance_files` (tolerance.md, tolerance.csv, tolerance_curves.csv and
tolerance.png, `plots.plot_tolerance`) and `read_tolerance_report` (the report of committed trial
lines, read only).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from .._core import ParameterError
from .bisection import DEFAULT_GRID, GRID_MATCH
from .cache import TrialCache
from .failures import step_names
from .tolerance_report import COMPARED_WITH, POOLED, ToleranceReport, tolerance_report
from .tolerance_units import DEFAULT_DIRECTIONS, Variant

__all__ = ["format_tolerance", "write_tolerance_files", "read_tolerance_report"]


def _mm(value: float | None, report: ToleranceReport) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if value < report.grid[0] - GRID_MATCH:
        return f"< {report.grid[0] * 1000:g}"
    return f"{value * 1000:g}"


def _p(value: float) -> str:
    return f"{value:.3g}"


def _per_variant(report: ToleranceReport, directions: Sequence[str], row) -> list[str]:
    """The table rows `row(variant, direction)` of every variant and direction (None: no row)."""
    return [line for variant in report.variants for direction in directions
            if (line := row(variant, direction)) is not None]


def _tolerance_row(report: ToleranceReport, variant: Variant, direction: str) -> str | None:
    s = report.summary(variant, direction)
    if s.units + s.incomplete == 0:  # no bisection (a one-point variant, or not in this direction)
        return None
    return (f"| {s.label} | {direction} | {s.units} | {_mm(s.q1_m, report)} | {_mm(s.median_m, report)} "
            f"| {_mm(s.q3_m, report)} | {s.below_grid} | {s.above_grid} | {s.incomplete} | {s.probes} |")


def _wilcoxon_row(report: ToleranceReport, variant: Variant, direction: str) -> str | None:
    w = report.wilcoxon(variant, direction)
    if w is None:
        return None
    return (f"| {variant.label} | {direction} | {w.pairs} | {w.positive} / {w.negative} / {w.zeros} "
            f"| {w.median_difference:+g} | {w.r_plus:g} / {w.r_minus:g} | {_p(w.p_value)} |")


def _curve_tables(report: ToleranceReport, directions: Sequence[str]) -> list[str]:
    lines = []
    for direction in directions:
        variants = [v for v in report.variants if report.complete_units(v, direction)]
        if not variants:
            continue
        lines += [f"### {direction}", "", "| error [mm] | " + " | ".join(v.label for v in variants) + " |",
                  "|---|" + "---|" * len(variants)]
        curves = [report.curve(v, direction) for v in variants]
        for index, r in enumerate(report.grid):
            lines.append(f"| {r * 1000:g} | " + " | ".join(str(c[index]) for c in curves) + " |")
        lines.append("")
    return lines


def _target_lines(report: ToleranceReport) -> list[str]:
    targets = report.target()
    if not targets:
        return ["The replay baseline is not among the units: no target error."]
    lines = []
    for row in targets:
        summary = row["replay_summary"]
        unfinished = (f" ({summary.incomplete} of its units are not finished yet)" if summary.incomplete else "")
        if row["error_m"] is None and summary.units == 0:
            lines.append(f"- {row['replay']} has no finished unit yet{unfinished}: the target error is not determined.")
            continue
        if row["error_m"] is None:
            lines.append(f"- {row['replay']} inserts both constraints in more than half of its {summary.units} finished "
                         f"units at every grid error{unfinished}: no target error on this grid.")
            continue
        if summary.incomplete:
            lines.append(f"- Of {row['replay']}'s units, {summary.incomplete} are not finished yet: the rates below are "
                         "over the finished units only.")
        rate = row["replay_rate"]
        lines.append(f"- Target error: {row['error_m'] * 1000:g} mm, the smallest grid error at which {row['replay']} "
                     f"inserts both constraints in at most half of its units (both directions pooled): {rate}"
                     + ("" if rate.trials >= 20 else f" (fewer than the issue's 20 trials: {rate.trials})") + ".")
        for entry in row["conditions"]:
            test = ""
            if "mcnemar" in entry:
                only_mine, only_normal, p = entry["mcnemar"]
                test = f"; against normal (exact McNemar): {only_mine} only it / {only_normal} only normal, p = {_p(p)}"
            lines.append(f"  - {entry['label']}: {entry['rate'] or '-'}"
                         + (" **>= 90%**" if entry["reaches_90"] else "") + test)
        reached = [e["label"] for e in row["conditions"] if e["reaches_90"]]
        lines.append(f"- Reached (>= 90% there): {', '.join(reached) if reached else 'by no condition'}.")
    return lines


def _one_point_lines(report: ToleranceReport) -> list[str]:
    lines = []
    for index, directions in report.one_point_errors():
        same = " (x+ and x- at 0 mm are one execution: one unit per seed)" if abs(report.grid[index]) <= GRID_MATCH else ""
        lines += ["", f"## At {report.grid[index] * 1000:g} mm ({', '.join(directions)}): the one-point probes", "",
                  "Variants probed at this error alone (a `--grid` of one point, e.g. the gain sweep), beside every "
                  "other variant's outcome here: a unit's trial at this error where it has one, else what its "
                  "tolerance implies" + same + ". Tests: exact McNemar against normal, zero and the replay baseline on "
                  "the same seeds and signs (only it / only the other, p).", "",
                  "| condition | both constraints [95% CI] | against normal | against zero | against replay |",
                  "|---|---|---|---|---|"]
        for row in report.at_error(index, directions):
            tests = [f"{row[n][0]} / {row[n][1]}, p = {_p(row[n][2])}" if n in row else "-" for n in COMPARED_WITH]
            lines.append(f"| {row['label']} | {row['rate']} | " + " | ".join(tests) + " |")
    return lines


def _monotonicity_lines(report: ToleranceReport) -> list[str]:
    violations = [(u, pair) for u in report.units for pair in u.violations]
    if not violations:
        checked = sum(len(u.observations) for u in report.units)
        return [f"Not seen violated in the {checked} cached trials of these units (the bisection alone cannot see "
                "it: other trials of a unit, e.g. a robustness run at other errors, are checked)."]
    return ([f"The assumption was seen violated in {len({id(u) for u, _ in violations})} unit(s) "
             "(a failure at an error with a success at a larger one, among the unit's cached trials and, at 0 mm, the "
             "other sign's trial, which is the same execution):"]
            + [f"- {u.variant.label} seed {u.seed} {u.direction}: fails at {f * 1000:g} mm, inserts at {s * 1000:g} mm"
               for u, (f, s) in violations])


def format_tolerance(report: ToleranceReport) -> str:
    """tolerance.md: provenance, tolerances, Wilcoxon tests against normal, curves, the target,
    failure locations, monotonicity."""
    directions = list(report.directions) + ([POOLED] if len(report.directions) > 1 else [])
    lines = ["# Tolerance study (dlomimic simulation)", ""]
    lines += [f"- {k}: {v}" for k, v in report.provenance().items()]
    lines += ["", "Per condition, seed and sign: the largest grid error at which the execution inserts both "
              "constraints, by bisection, assuming success is monotone in the error (docs/experiments.md). "
              f"A unit failing at every grid error counts as `< {report.grid[0] * 1000:g}` (one grid step below "
              f"the first), one inserting at every error as {report.grid[-1] * 1000:g} mm (censored).", "",
              "## Tolerances [mm]", "",
              "| condition | direction | units | Q1 | median | Q3 | below grid | at the top | incomplete | probes |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    lines += _per_variant(report, directions, lambda v, d: _tolerance_row(report, v, d))
    lines += ["", "## Paired Wilcoxon signed-rank tests against normal", "",
              "Each condition's tolerances against those of normal on the same set-up with the paper's phases, "
              "on the units both completed (the same seed and sign: the same placement). Two-sided, exact "
              "(the sign-flip distribution of the observed ranks, ties included); zero differences by Pratt's "
              "method (ranked, then dropped). higher / lower / equal: pairs where the condition's tolerance is "
              "above / below / equal to normal's.", "",
              "| condition | direction | pairs | higher / lower / equal | median difference [mm] | R+ / R- | p |",
              "|---|---|---|---|---|---|---|"]
    lines += _per_variant(report, directions, lambda v, d: _wilcoxon_row(report, v, d))
    lines += ["", "## Success against the error", "",
              "The fraction of units whose tolerance is >= r (under monotonicity: the rate of inserting both "
              "constraints at r), with its 95% Wilson interval.", ""]
    lines += _curve_tables(report, directions)
    lines += ["## The target", ""] + _target_lines(report)
    lines += _one_point_lines(report)
    lines += ["", "## Where the failures happened", "",
              "Every failing probe of the bisections and of the one-point runs by where it failed "
              "(`dlomimic.experiments.failures`: an early stop's reason and combined state, or what was missing when "
              "the plan ran to its end).", "",
              "| condition | direction | location | failing probes |", "|---|---|---|---|"]
    for (label, direction), counts in sorted(report.failures().items()):
        for location, count in sorted(counts.items(), key=lambda item: (-item[1], item[0])):
            lines.append(f"| {label} | {direction} | {location} | {count} |")
    lines += ["", "## Monotonicity", ""] + _monotonicity_lines(report)
    return "\n".join(lines) + "\n"


def write_tolerance_files(report: ToleranceReport, out: str | Path) -> None:
    """tolerance.md, tolerance.csv (one row per unit), tolerance_curves.csv (one row per variant,
    direction and grid error) and tolerance.png in `out`."""
    import csv

    from ..figures import plot_tolerance

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "tolerance.md").write_text(format_tolerance(report))
    names = step_names(record["result"] for u in report.units for _, _, record in u.observations)
    with open(out / "tolerance.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["condition", "variant", "direction", "seed", "tolerance_m", "below_grid", "above_grid",
                         "probes", "probed", "first_failure_m", "first_failure_location", "violations"])
        for u in report.units:
            index = u.tolerance_index
            writer.writerow([u.variant.condition, u.variant.label, u.direction, u.seed,
                             "" if u.tolerance_m is None else u.tolerance_m, int(u.below_grid), int(u.above_grid),
                             len(u.bisection.probes),
                             " ".join(f"{u.grid[i]:g}:{'ok' if ok else 'fail'}" for i, ok in u.bisection.probes),
                             "" if index is None or index + 1 >= len(u.grid) else u.grid[index + 1],
                             report.first_failure_location(u, names) or "",
                             " ".join(f"{f:g}<{s:g}" for f, s in u.violations)])
    directions = list(report.directions) + ([POOLED] if len(report.directions) > 1 else [])
    with open(out / "tolerance_curves.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["variant", "direction", "base_error_m", "units", "successes", "rate", "ci_low", "ci_high"])
        for variant in report.variants:
            for direction in directions:
                for r, rate in zip(report.grid, report.curve(variant, direction)):
                    if rate is not None:
                        writer.writerow([variant.label, direction, r, rate.trials, rate.successes, rate.rate,
                                         rate.low, rate.high])
    plot_tolerance(report, out / "tolerance.png")


def read_tolerance_report(out: str | Path | Sequence[str | Path], grid: Sequence[float] = DEFAULT_GRID,
                          directions: Sequence[str] = DEFAULT_DIRECTIONS, demo_sha256: str | None = None) -> ToleranceReport:
    """The report of `out/trials.jsonl` (or of a trials file given as `out`, or of several: a
    study committed in parts), read only; a key in several files counts once (its first line)."""
    paths = [Path(out)] if isinstance(out, (str, Path)) else [Path(p) for p in out]
    paths = [p / "trials.jsonl" if p.is_dir() else p for p in paths]
    records: dict[str, Mapping[str, Any]] = {}
    for path in paths:
        if not path.exists():
            raise ParameterError(f"no trial lines at {str(path)!r} (expected OUT/trials.jsonl of a tolerance or "
                                 "robustness run)")
        for key, record in TrialCache(path).records.items():
            records.setdefault(key, record)
    report = tolerance_report(records.values(), grid, directions, demo_sha256)
    if not report.units:
        raise ParameterError(f"{', '.join(map(str, paths))}: no trial at a grid error with direction "
                             f"{', '.join(report.directions)}")
    return report
