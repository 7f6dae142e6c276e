#!/usr/bin/env python3
"""Compare two trial caches pair by pair: the same condition and seed, run two ways.

    .venv/bin/python tools/paired_trials.py OFF.jsonl TANK.jsonl [--labels off,tank] [--conditions normal,high]

Prints a Markdown table per condition: the pairs both caches hold, successes (constraint 1, 2, both)
of each, the exact McNemar p-value on "both", the mean time and mean peak force of each, and how many
pairs gave the very same result (constraints, time and peak force equal to the last bit). Used for
docs/control.md's tank-against-off Table II (issue 13).
"""
from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from dlomimic.experiments.cache import TrialCache
from dlomimic.experiments.stats import mcnemar_exact


def load(path: Path) -> dict[tuple[str, int], dict]:
    """(condition, seed) -> result of a trial cache, read by the experiments' own `TrialCache`."""
    if not path.exists():
        raise SystemExit(f"{path}: no such trial cache")
    return {(r["condition"], int(r["seed"])): r["result"] for r in TrialCache(path).records.values()}


def same(a: dict, b: dict) -> bool:
    return all(a[k] == b[k] for k in ("constraint_1", "constraint_2", "time_s", "peak_force_n"))


def table(a: dict, b: dict, labels: tuple[str, str], conditions: list[str]) -> str:
    la, lb = labels
    lines = [f"| condition | pairs | {la}: c1 / c2 / both | {lb}: c1 / c2 / both | McNemar p (both) | "
             f"time {la} / {lb} [s] | peak force {la} / {lb} [N] | identical pairs |",
             "|---|---|---|---|---|---|---|---|"]
    for condition in conditions:
        seeds = sorted(s for c, s in set(a) & set(b) if c == condition)
        if not seeds:
            continue
        ra, rb = [a[(condition, s)] for s in seeds], [b[(condition, s)] for s in seeds]

        def counts(rs):
            return " / ".join(str(sum(bool(r[k]) for r in rs)) for k in ("constraint_1", "constraint_2", "success"))

        _, _, p = mcnemar_exact([bool(r["success"]) for r in ra], [bool(r["success"]) for r in rb])
        mean = statistics.fmean
        lines.append(f"| {condition} | {len(seeds)} (seeds {seeds[0]}-{seeds[-1]}) | {counts(ra)} | {counts(rb)} | "
                     f"{p:.3g} | {mean(r['time_s'] for r in ra):.2f} / {mean(r['time_s'] for r in rb):.2f} | "
                     f"{mean(r['peak_force_n'] for r in ra):.2f} / {mean(r['peak_force_n'] for r in rb):.2f} | "
                     f"{sum(same(x, y) for x, y in zip(ra, rb))}/{len(seeds)} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--labels", default="a,b", help="names of the two caches (default a,b)")
    parser.add_argument("--conditions", default="zero,normal,high,replay")
    args = parser.parse_args()
    labels = tuple(args.labels.split(","))
    if len(labels) != 2:
        raise SystemExit(f"--labels: two names separated by a comma, got {args.labels!r}")
    print(table(load(args.a), load(args.b), labels, args.conditions.split(",")))


if __name__ == "__main__":
    main()
