"""Table II, properly: N paired trials per condition (zero, normal, high, replay baseline).

Writes, in `out/`: `trials.jsonl` (the cache, one line per trial), `table2.csv` (one row per
condition, every figure) and `table2.md` (the table with its provenance: trial count, seeds, date,
machine, demonstration digest).
"""
from __future__ import annotations

import csv
import datetime
import math
import platform
from pathlib import Path
from typing import Sequence

from ..execution.forces import KINDS
from .executors import TrialProgress, run_trials
from .stats import GroupSummary, mcnemar_exact, summarize
from .trials import TABLE2_CONDITIONS, TrialFunction, TrialOptions, paired_specs, run_execution_trial

__all__ = ["run_table2", "options_info", "format_table2", "format_peaks", "format_safety_stops", "format_paired", "paired_comparisons", "write_csv", "provenance"]


def provenance(demo: str | Path, trials: int, first_seed: int, workers: int, scheduler: str | None) -> dict:
    import os

    return {
        "demo": str(demo),
        "trials_per_condition": trials,
        "seeds": f"{first_seed}..{first_seed + trials - 1} (paired across conditions)",
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cpus, {platform.platform()}",
        "executor": scheduler if scheduler else f"{workers} local process(es)",
    }


def options_info(options: TrialOptions) -> dict:
    """The provenance lines of a study's execution options (Table II's, the robustness study's)."""
    control, run, band = options.control, options.run, options.control.internal_force_band
    return {"perception": run.perception, "carry": control.carry, "passivity": control.passivity or "off",
            "grasp_retries": control.grasp_retries or 0,
            "grasp_contact_force": f"{control.grasp_contact_force:g} N" if control.grasp_contact_force else "off",
            "internal_force_band": "off" if band is None else f"{band[0]:g}, {band[1]:g} N",
            "register_references": "on" if control.register_references else "off", "vision_axis": run.vision_axis,
            "camera": options.perturbation.sensor or f"{1000 * options.perturbation.draw(0).depth_noise:g} mm depth noise",
            "scene": ", ".join(f"{k} = {v:g}" for k, v in sorted(options.scene.items())) or "the demonstration's"}


def _fmt(value: float, digits: int = 1) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def format_table2(summaries: Sequence[GroupSummary], info: dict | None = None) -> str:
    """The markdown table: success rates with 95% Wilson intervals, time and peak force."""
    lines = []
    if info:
        lines += ["# Table II (dlomimic simulation)", ""]
        lines += [f"- {key}: {value}" for key, value in info.items()]
        lines += [""]
    lines += ["| condition | trials | constraint 1 [95% CI] | constraint 2 [95% CI] | both [95% CI] "
              "| time mean ± std [s] | peak force M mean / max [N] | peak G / S / M / I max [N] "
              "| internal force [N] | statuses | safety stops at |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        statuses = ", ".join(f"{k or '?'}: {v}" for k, v in sorted(s.statuses.items()))
        lines.append(f"| {s.label} | {s.trials} | {s.constraint_1} | {s.constraint_2} | {s.success} "
                     f"| {_fmt(s.time_mean_s)} ± {_fmt(s.time_std_s)} "
                     f"| {_fmt(s.peak_force_mean_n)} / {_fmt(s.peak_force_max_n)} | {format_peaks(s)} "
                     f"| {_fmt(s.internal_force_max_n)} | {statuses} | {format_safety_stops(s)} |")
    lines += ["", "Peak force M is the Manipulate primitives' (both arms; the figure of the older "
              "tables); peak G / S / M / I is the largest per-trial peak |f| of each primitive kind over "
              "every recorded cycle (`-`: not reported, trial lines from before); internal force is the "
              "signed f_int (+ the hands pull the tube apart, - they push it together) of the trial with "
              "the largest |f_int| while both hands held the tube (docs/execution.md)."]
    if any(ins.trials for s in summaries for ins in s.insertions):
        lines += ["", "Each insertion on its own (success above is the final configuration): in how many "
                  "trials the constraint held the tube at some time, when it first did (mean ± std over "
                  "those trials, robot time [s]) and in how many it let the tube go again afterwards.", "",
                  "| condition | constraint 1 inserted | first at [s] | lost again "
                  "| constraint 2 inserted | first at [s] | lost again |",
                  "|---|---|---|---|---|---|---|"]
        for s in summaries:
            cells = []
            for ins in s.insertions:
                cells += [f"{ins.inserted}/{ins.trials}", f"{_fmt(ins.first_time_mean_s)} ± {_fmt(ins.first_time_std_s)}",
                          f"{ins.lost}/{ins.inserted}"]
            lines.append(f"| {s.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def format_peaks(summary: GroupSummary) -> str:
    """"G / S / M / I" maxima of a group's per-kind peaks [N] ("-" where unknown)."""
    return " / ".join(_fmt(summary.peak_force_by_kind_max_n.get(kind)) for kind in KINDS)


def format_safety_stops(summary: GroupSummary) -> str:
    """"G_l S_r: 3, ..." (the combined states the group's safety stops happened in), "-" if none."""
    return ", ".join(f"{state}: {n}" for state, n in sorted(summary.safety_stops.items())) or "-"


def paired_comparisons(records: Sequence[dict], reference: str, others: Sequence[str]) -> list[dict]:
    """Exact McNemar tests of `reference` against each other condition on the seeds both ran, for
    constraint 1, constraint 2 and both (see `stats.mcnemar_exact`)."""
    by_condition: dict[str, dict[int, dict]] = {}
    for record in records:
        by_condition.setdefault(record["condition"], {})[record["seed"]] = record["result"]
    rows = []
    for other in others:
        if other == reference or other not in by_condition or reference not in by_condition:
            continue
        seeds = sorted(set(by_condition[reference]) & set(by_condition[other]))
        row = {"reference": reference, "other": other, "pairs": len(seeds)}
        for name in ("constraint_1", "constraint_2", "success"):
            a = [bool(by_condition[reference][s][name]) for s in seeds]
            b = [bool(by_condition[other][s][name]) for s in seeds]
            n_ab, n_ba, p = mcnemar_exact(a, b)
            row |= {f"{name}_reference_only": n_ab, f"{name}_other_only": n_ba, f"{name}_p": p}
        rows.append(row)
    return rows


def format_paired(rows: Sequence[dict]) -> str:
    """Markdown: discordant pairs (reference only / other only) and the exact McNemar p-value; a
    first column "error [mm]" when the rows carry `base_error_m` (the robustness study's)."""
    by_error = bool(rows) and "base_error_m" in rows[0]
    lines = [("| error [mm] " if by_error else "") + "| comparison | pairs | constraint 1: ref only / other only, p "
             "| constraint 2 | both |", "|---" * (6 if by_error else 5) + "|"]
    for r in rows:
        cells = [f"{r[f'{n}_reference_only']} / {r[f'{n}_other_only']}, p = {r[f'{n}_p']:.3g}"
                 for n in ("constraint_1", "constraint_2", "success")]
        lines.append((f"| {r['base_error_m'] * 1000:g} " if by_error else "")
                     + f"| {r['reference']} vs {r['other']} | {r['pairs']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, summaries: Sequence[GroupSummary], extra: Sequence[dict] | None = None) -> None:
    rows = [({} if extra is None else dict(extra[i])) | s.row() for i, s in enumerate(summaries)]
    with open(path, "w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def run_table2(demo: str | Path, out: str | Path, *, trials: int = 20, workers: int = 1,
               scheduler: str | None = None, first_seed: int = 0,
               conditions: Sequence[str] = TABLE2_CONDITIONS,
               trial_function: TrialFunction = run_execution_trial, on_trial: TrialProgress | None = None,
               demo_sha256: str | None = None, options: TrialOptions = TrialOptions()) -> list[GroupSummary]:
    """Run (or resume) Table II and write its files in `out`; returns one summary per condition.
    options: the executions' (TrialOptions: the error model, the controller, the perception, the
    scene's overrides; the defaults: the paper's); on_trial: `run_trials`' progress report."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs = paired_specs(demo, conditions, trials, first_seed=first_seed, demo_sha256=demo_sha256, options=options)
    records = run_trials(specs, trial_function, cache=out / "trials.jsonl", workers=workers,
                         scheduler=scheduler, on_trial=on_trial)
    summaries = [summarize(condition, [r["result"] | {"seed": r["seed"]} for r in records
                                       if r["condition"] == condition])
                 for condition in conditions]
    info = provenance(demo, trials, first_seed, workers, scheduler) | {
        "demo_sha256": specs[0].demo_sha256} | options_info(options)
    paired = paired_comparisons(records, "normal", conditions)
    text = format_table2(summaries, info)
    if paired:
        text += ("\nPaired comparisons (the same seeds, i.e. the same platform placements; exact McNemar test "
                 "on the discordant pairs):\n\n" + format_paired(paired))
    (out / "table2.md").write_text(text)
    write_csv(out / "table2.csv", summaries)
    return summaries
