"""The generalization study's files (`GeneralizeReport.write`): generalize.md (the tables),
generalize.csv (one row per fixed point and variant) and generalize.png (`dlomimic.figures.plot_generalize`)."""
from __future__ import annotations

import csv
import math
from pathlib import Path

from .generalize_properties import PROPERTIES, SIDES

__all__ = ["format_generalize", "write_files"]


def _p(value: float) -> str:
    return f"{value:.3f}" if value >= 0.001 else f"{value:.1e}"


def format_generalize(report) -> str:
    """The study as Markdown: the fixed points, the demonstrated scene, the bisections' limits."""
    scene = report.scene
    lines = ["# Generalization study: one demonstration, other tubes and clips", "",
             "Each execution changes one field of the demonstration's scene (the demonstration itself is the nominal "
             "tube); the paper's base error (1 cm, box) on paired seeds. Both constraints inserted at the end; 95% "
             "Wilson intervals; McNemar: exact test on the pairs where the variant and the replay differ "
             "(b: only the variant inserts, c: only the replay).", ""]
    lines += [f"- {name}: {value}" for name, value in report.info.items()]
    lines += ["", "## Fixed points", "",
              "| property | value | variant | both constraints | vs replay (b / c, p) | failures |", "|---|---|---|---|---|---|"]
    for row in report.rows:
        test = "" if row.mcnemar is None else f"{row.mcnemar[0]} / {row.mcnemar[1]}, p = {_p(row.mcnemar[2])}"
        failures = "; ".join(f"{label} ({count})" for label, count in row.failures) or "-"
        lines.append(f"| {row.field} | {row.label} ({row.value:g}) | {row.variant} | {row.rate} | {test} | {failures} |")
    if report.nominal:
        lines += ["", "## The demonstrated scene (the same seeds, lines of the study's file)", "",
                  "| variant | both constraints |", "|---|---|"]
        lines += [f"| {variant} | {rate} |" for variant, rate in report.nominal.items()]
    if report.comparisons:
        lines += ["", "## Each fix against the variant it builds on (paired units)", "",
                  "McNemar: b = only the variant with the fixes inserts, c = only the one it builds on.", "",
                  "| point | variant | against | units | both constraints | the one it builds on | b / c, p |",
                  "|---|---|---|---|---|---|---|"]
        for c in report.comparisons:
            b, c_, p = c.mcnemar
            lines.append(f"| {c.label} | {c.variant} | {c.base} | {c.units} | {c.successes}/{c.units} | "
                         f"{c.base_successes}/{c.units} | {b} / {c_}, p = {_p(p)} |")
    if report.limits:
        lines += ["", "## How far each side carries (bisection per unit)", "",
                  "Per property and side: over the units, the last grid value that still inserts both constraints "
                  "(`none`: not even the demonstrated scene; `end`: the whole side to the range's end inserts).", "",
                  "| property | side | variant | units | last success: nearest / median / farthest | units inserting to the end |",
                  "|---|---|---|---|---|---|"]
        for name in PROPERTIES:
            for side in SIDES:
                for variant in dict.fromkeys(limit.variant for limit in report.limits):
                    found = [lim for lim in report.limits if (lim.field, lim.side, lim.variant) == (name, side, variant)]
                    if not found:
                        continue
                    nominal = float(scene[name])
                    values = sorted((lim.last_success for lim in found if lim.last_success is not None),
                                    key=lambda v: abs(math.log(v / nominal)) if PROPERTIES[name].log else abs(v - nominal))
                    spread = (" / ".join(PROPERTIES[name].label(v, scene) for v in
                                         (values[0], values[len(values) // 2], values[-1])) if values else "none")
                    to_end = sum(lim.first_failure is None for lim in found)
                    lines.append(f"| {name} | {side} | {variant} | {len(found)} | {spread} | {to_end} |")
    lines += ["", "## Monotonicity", ""]
    lines += [f"- {text}" for text in report.violations] or ["No trial contradicts a bisection's finding."]
    return "\n".join(lines) + "\n"


def write_files(report, out: str | Path) -> None:
    from ..figures import plot_generalize

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "generalize.md").write_text(format_generalize(report))
    with open(out / "generalize.csv", "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["field", "value", "label", "variant", "successes", "trials", "rate", "wilson_low",
                         "wilson_high", "mcnemar_b", "mcnemar_c", "mcnemar_p", "failures"])
        for row in report.rows:
            test = row.mcnemar or ("", "", "")
            writer.writerow([row.field, row.value, row.label, row.variant, row.rate.successes, row.rate.trials,
                             row.rate.rate, row.rate.low, row.rate.high, *test,
                             "; ".join(f"{label} ({count})" for label, count in row.failures)])
    if report.rows:
        plot_generalize(report, out / "generalize.png")
