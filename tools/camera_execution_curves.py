#!/usr/bin/env python3
"""Execution success against the head camera: normal and the replay on Table II's seeds 0-9 (the
offset layout, the seed-0 demonstration), both constraints, for each camera (Gaussian depth noise
0, 2 and 4 mm; the Kinect v1 preset) and each tube-axis estimate (marker-only, the default, and
the tube-refined fit), from committed trial lines only (no execution):

    .venv/bin/python tools/camera_execution_curves.py [--out docs/results/camera]

The 2 mm lines are Table II's (docs/results/table2_offset_trials.jsonl, marker; table2_tube/,
tube); the others come from `dlomimic experiment table2 --trials 10 --conditions normal,replay
--depth-noise M | --sensor kinect_v1 [--vision-axis tube]` (docs/results/camera/<camera>_<axis>/).
Writes camera_execution.md (rates with 95% Wilson intervals, exact McNemar tube against marker on
the paired seeds, where the failures happen) and camera_execution.png.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from dlomimic.experiments.failures import failure_location, step_names, succeeded
from dlomimic.experiments.stats import RateSummary, mcnemar_exact

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
CAMERAS = (("0 mm", "noise0"), ("2 mm", None), ("4 mm", "noise4"), ("Kinect v1", "kinect_v1"))
AXES = ("marker", "tube")
CONDITIONS = ("normal", "replay")
SEEDS = range(10)


def _file(camera: str | None, axis: str) -> Path:
    if camera is None:
        return RESULTS / ("table2_offset_trials.jsonl" if axis == "marker" else "table2_tube/trials.jsonl")
    return RESULTS / "camera" / f"{camera}_{axis}" / "trials.jsonl"


def outcomes() -> dict:
    """(camera label, axis, condition) -> {seed: result} over SEEDS (the lines that exist)."""
    table = {}
    for label, camera in CAMERAS:
        for axis in AXES:
            path = _file(camera, axis)
            lines = [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
            for condition in CONDITIONS:
                table[label, axis, condition] = {
                    line["seed"]: line["result"] for line in lines
                    if line["condition"] == condition and line["seed"] in SEEDS
                    and json.loads(line["key"]).get("base_error") is None}
    return table


def markdown(table: dict) -> str:
    names = step_names(r for results in table.values() for r in results.values())
    lines = ["# Execution success against the head camera", "",
             "Both constraints inserted, offset layout, seed-0 demonstration, Table II's seeds 0-9 (paired: the same "
             "base placement per seed in every row); 95% Wilson intervals. McNemar: tube-refined against marker-only on "
             "the seeds both ran (b: only the tube-refined inserts, c: only the marker-only).", "",
             "| camera | condition | marker-only axis (default) | tube-refined axis | tube vs marker (b / c, p) | "
             "failures, marker / tube |", "|---|---|---|---|---|---|"]
    for label, _ in CAMERAS:
        for condition in CONDITIONS:
            marker, tube = table[label, "marker", condition], table[label, "tube", condition]
            cells = [str(RateSummary.of([succeeded(r) for r in group.values()])) if group else "not run"
                     for group in (marker, tube)]
            paired = sorted(set(marker) & set(tube))
            test = "-"
            if paired:
                b, c, p = mcnemar_exact([succeeded(tube[s]) for s in paired], [succeeded(marker[s]) for s in paired])
                test = f"{b} / {c}, p = {p:.2g}"
            failures = " / ".join("; ".join(sorted({failure_location(r, names) for r in group.values()
                                                    if not succeeded(r)})) or "-" for group in (marker, tube))
            lines.append(f"| {label} | {condition} | {cells[0]} | {cells[1]} | {test} | {failures} |")
    return "\n".join(lines) + "\n"


def figure(table: dict, path: Path) -> None:
    import numpy as np

    from dlomimic.figures import pyplot

    plt = pyplot()
    fig, axes = plt.subplots(1, len(CONDITIONS), figsize=(10, 4), sharey=True)
    x = np.arange(len(CAMERAS))
    for axis_plot, condition in zip(axes, CONDITIONS):
        for index, axis in enumerate(AXES):
            rates = [RateSummary.of([succeeded(r) for r in table[label, axis, condition].values()])
                     if table[label, axis, condition] else None for label, _ in CAMERAS]
            shown = [i for i, r in enumerate(rates) if r is not None]
            y = np.array([rates[i].rate for i in shown])
            err = np.array([[rates[i].rate - rates[i].low for i in shown], [rates[i].high - rates[i].rate for i in shown]])
            axis_plot.errorbar(x[shown] + (index - 0.5) * 0.12, y, yerr=err, marker="o", capsize=3,
                               label=f"{axis} axis" + (" (default)" if axis == "marker" else ""))
        axis_plot.set_xticks(x, [label for label, _ in CAMERAS])
        axis_plot.set_title(f"{condition}, seeds 0-9")
        axis_plot.set_xlabel("head camera (Gaussian depth noise std, or the preset)")
        axis_plot.set_ylim(-0.05, 1.05)
        axis_plot.grid(alpha=0.3)
    axes[0].set_ylabel("both constraints (95% Wilson)")
    axes[-1].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(RESULTS / "camera"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = outcomes()
    text = markdown(table)
    (out / "camera_execution.md").write_text(text)
    figure(table, out / "camera_execution.png")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
