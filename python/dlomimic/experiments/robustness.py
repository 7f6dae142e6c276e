"""Robustness study: success of each constraint against the base positioning error magnitude.

The paper's future work: for each magnitude r (default 0 to 0.03 m in 0.005 m steps) and each
condition, N paired trials whose base offset (dx, dy) has magnitude exactly r. `direction` picks
its heading (`PerturbationModel(base_error=r, direction=direction)`):

- "radial" (default): heading ~ U(0, 2 pi) from the seed, |(dx, dy)| = r;
- "x": dx = +-r, across the walls of the constraints (the direction the 5 mm clearance between
  the tube and a wall is in); "y": dy = +-r, along the tube;
- "box": the paper's dx, dy ~ U(-r, r) (r is then a bound, not the magnitude).

Writes `trials.jsonl`, `robustness.csv`, `robustness.md` (successes per magnitude and condition,
and per magnitude the exact McNemar test of each condition against normal on the same seeds) and
`robustness.png` (one curve per condition, 95% Wilson intervals) in `out/`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .._core import ParameterError, RunReason
from .executors import TrialProgress, run_trials
from .stats import GroupSummary, summarize
from ..figures import plot_robustness
from .table2 import (_fmt, format_paired, format_peaks, format_safety_stops, options_info, paired_comparisons, provenance,
                     write_csv)
from .trials import (ERROR_DIRECTIONS, TABLE2_CONDITIONS, TrialFunction, TrialOptions, demo_digest, paired_specs,
                     run_execution_trial)

__all__ = ["DEFAULT_MAGNITUDES", "run_robustness", "plot_robustness", "format_robustness", "read_robustness_csv"]

#: Base positioning error magnitudes [m]: 0 to 0.03 m in 5 mm steps (the paper's placement error is 0.01 m).
DEFAULT_MAGNITUDES = tuple(round(0.005 * i, 4) for i in range(7))


def run_robustness(demo: str | Path, out: str | Path, *, magnitudes: Sequence[float] = DEFAULT_MAGNITUDES,
                   conditions: Sequence[str] = TABLE2_CONDITIONS, trials: int = 10, workers: int = 1,
                   scheduler: str | None = None, first_seed: int = 0,
                   trial_function: TrialFunction = run_execution_trial, on_trial: TrialProgress | None = None,
                   demo_sha256: str | None = None, direction: str = "radial",
                   options: TrialOptions = TrialOptions()) -> dict[tuple[str, float], GroupSummary]:
    """Summaries by (condition, magnitude); writes the files in `out`. options: the executions'
    (TrialOptions; its base error is the study's: the paper's in `options`); on_trial: `run_trials`'
    progress report."""
    magnitudes = [float(m) for m in magnitudes]
    if not magnitudes or any(not np.isfinite(m) or m < 0.0 for m in magnitudes):
        raise ParameterError(f"magnitudes must be a non-empty list of values >= 0 m; got {magnitudes}")
    if direction not in ERROR_DIRECTIONS:
        raise ParameterError(f"direction must be one of {', '.join(ERROR_DIRECTIONS)}; got {direction!r}")
    options.check_paper_base_error("the robustness study")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    specs = [spec for magnitude in magnitudes
             for spec in paired_specs(demo, conditions, trials, first_seed=first_seed, demo_sha256=sha,
                                      options=options.at_base_error(magnitude, direction))]
    records = run_trials(specs, trial_function, cache=out / "trials.jsonl", workers=workers,
                         scheduler=scheduler, on_trial=on_trial)
    summaries: dict[tuple[str, float], GroupSummary] = {}
    for condition in conditions:
        for magnitude in magnitudes:
            group = [r["result"] | {"seed": r["seed"]} for r in records
                     if r["condition"] == condition and r["spec"]["base_error"] == magnitude]
            summaries[(condition, magnitude)] = summarize(f"{condition}@{magnitude:g}m", group)
    write_csv(out / "robustness.csv", list(summaries.values()),
              [{"condition": c, "base_error_m": m} for c, m in summaries])
    plot_robustness(summaries, out / "robustness.png", direction=direction)
    info = provenance(demo, trials, first_seed, workers, scheduler) | {
        "demo_sha256": sha, "direction": direction} | options_info(options)
    paired = [row | {"base_error_m": magnitude} for magnitude in magnitudes
              for row in paired_comparisons([r for r in records if r["spec"]["base_error"] == magnitude],
                                            "normal", conditions)]
    (out / "robustness.md").write_text(format_robustness(summaries, info, paired))
    return summaries


def read_robustness_csv(path: str | Path) -> dict[tuple[str, float], GroupSummary]:
    """The summaries by (condition, magnitude) of a `robustness.csv` (to redraw the figure from
    the committed results without re-running the trials: `dlomimic experiment robustness-plot`)."""
    import csv

    try:
        with open(path, newline="") as stream:
            rows = list(csv.DictReader(stream))
    except OSError as error:
        raise ParameterError(f"cannot read {str(path)!r}: {error.strerror}") from None
    if not rows:
        raise ParameterError(f"{path}: no summary rows")
    summaries = {}
    for index, row in enumerate(rows):
        try:
            key = (row["condition"], float(row["base_error_m"]))
        except (KeyError, ValueError):
            raise ParameterError(f"{path}: row {index + 2} has no condition / base_error_m: it is not a "
                                 f"robustness.csv") from None
        summaries[key] = GroupSummary.from_row(row)
    return summaries


def format_robustness(summaries: dict[tuple[str, float], GroupSummary], info: dict | None = None,
                      paired: Sequence[dict] = ()) -> str:
    """Markdown: one row per magnitude, per condition the successes of constraint 1 and 2 and the
    execution statuses other than done; the forces; the paired comparisons (`paired`: rows of
    `table2.paired_comparisons` with their `base_error_m`)."""
    conditions = list(dict.fromkeys(c for c, _ in summaries))
    magnitudes = sorted({m for _, m in summaries})
    lines = ["# Robustness (dlomimic simulation)", ""] + [f"- {k}: {v}" for k, v in (info or {}).items()]
    lines += ["", "| error [mm] | " + " | ".join(f"{c}: c1, c2" for c in conditions) + " |",
              "|---|" + "---|" * len(conditions)]
    for m in magnitudes:
        cells = []
        for c in conditions:
            s = summaries[(c, m)]
            other = ", ".join(f"{k or '?'} {v}" for k, v in sorted(s.statuses.items()) if k != RunReason.done.name)
            cells.append(f"{s.constraint_1.successes}/{s.trials}, {s.constraint_2.successes}/{s.trials}"
                         + (f" ({other})" if other else ""))
        lines.append(f"| {m * 1000:g} | " + " | ".join(cells) + " |")
    lines += ["", "Forces: the largest per-trial peak |f| per primitive kind G / S / M / I [N], the internal "
              "force of the trial with the largest |f_int| [N] (+ pulling apart), and the combined states "
              "of the safety stops (`-`: none or not reported).", "",
              "| error [mm] | " + " | ".join(f"{c}: G / S / M / I; f_int; stops" for c in conditions) + " |",
              "|---|" + "---|" * len(conditions)]
    for m in magnitudes:
        cells = [f"{format_peaks(summaries[(c, m)])}; {_fmt(summaries[(c, m)].internal_force_max_n)}; "
                 f"{format_safety_stops(summaries[(c, m)])}" for c in conditions]
        lines.append(f"| {m * 1000:g} | " + " | ".join(cells) + " |")
    if paired:
        lines += ["", "Paired comparisons per error (the same seeds, i.e. the same placements; exact McNemar test on "
                  "the discordant pairs: seeds where only one of the two succeeded):", "",
                  format_paired(paired).rstrip("\n")]
    return "\n".join(lines) + "\n"
