#!/usr/bin/env python3
"""The tube's discretisation study (issue 10): outcome, time, peak force and cost against the
number of capsule segments, everything else of the scene unchanged.

    .venv/bin/python tools/segment_study.py [--counts 20,25,30,40] [--demo-seeds 0,1,2]
        [--trials 8] [--conditions normal,replay] [--out results/segments] [--workers 1]
        [--reuse 25=results/demo.h5:docs/results/table2_offset_trials.jsonl]

For each segment count N it
1. records the virtual operator's demonstrations (`record_demonstration(..., scene_overrides=
   {"tube_segments": N})`) for every --demo-seeds seed into OUT/N/demo_seed<S>.h5, with the
   outcome and the wall time in OUT/N/demo_seed<S>.json (kept: a re-run records only what is missing);
2. runs the paired Table II trials of the seed-0 demonstration (`run_table2`, --conditions, seeds
   0 .. trials-1) into OUT/N/table2/ (its trial cache: a re-run resumes).
`--reuse N=DEMO:TRIALS` takes an existing seed-0 demonstration and its trial lines for count N (the
default scene's committed Table II) instead of recording and running them anew.
At the end it prints the Markdown tables of docs/performance.md's discretisation section.
Each segment is a capsule of length L / N with a ball joint of stiffness EI / (L / N) at each node
(cpp/src/sim/scene.cpp), so the bending stiffness, mass and length of the tube do not depend on N.
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import time
from pathlib import Path

import dlomimic
from dlomimic.experiments.cache import TrialCache
from dlomimic.experiments.table2 import run_table2
from dlomimic.operator import record_demonstration


def record(n: int, seed: int, out: Path) -> dict:
    """The operator's demonstration with N segments (recorded unless its summary exists)."""
    summary_path = out / f"demo_seed{seed}.json"
    if summary_path.exists():
        return json.loads(summary_path.read_text())
    start_cpu, start_wall = time.process_time(), time.perf_counter()
    try:
        result = record_demonstration(out / f"demo_seed{seed}.h5", seed=seed, overwrite=True,
                                      scene_overrides={"tube_segments": n})
    except dlomimic.Error as error:  # e.g. the operator pushed into a safety stop: an outcome too
        summary = {"segments": n, "seed": seed, "constraint_1": False, "constraint_2": False,
                   "error": str(error), "wall_s": time.perf_counter() - start_wall,
                   "cpu_s": time.process_time() - start_cpu}
    else:
        summary = {"segments": n, "seed": seed, "constraint_1": bool(result.constraints[0]),
                   "constraint_2": bool(result.constraints[1]), "duration_s": result.duration,
                   "wall_s": result.wall_time, "cpu_s": time.process_time() - start_cpu}
    summary_path.write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def trials_of(n: int, out: Path, conditions: list[str], trials: int, workers: int,
              reuse: dict[int, tuple[Path, Path]]) -> list[dict]:
    """The paired trials of the seed-0 demonstration with N segments, condition-major."""
    table = out / "table2"
    table.mkdir(parents=True, exist_ok=True)
    if n in reuse:
        demo, lines = reuse[n]
        if not (table / "trials.jsonl").exists():
            shutil.copyfile(lines, table / "trials.jsonl")
    else:
        demo = out / "demo_seed0.h5"
    run_table2(demo, table, trials=trials, workers=workers, conditions=conditions, progress=True)
    wanted = {(c, s) for c in conditions for s in range(trials)}
    return [r for r in TrialCache(table / "trials.jsonl").records.values() if (r["condition"], r["seed"]) in wanted]


def mean(values) -> float:
    values = [v for v in values if v == v]
    return statistics.fmean(values) if values else float("nan")


def tables(counts: list[int], demos: dict[int, list[dict]], runs: dict[int, list[dict]],
           conditions: list[str]) -> str:
    lines = ["| segments | operator seeds: both constraints | demo wall [s] (seed 0) | demo CPU real-time factor |",
             "|---|---|---|---|"]
    for n in counts:
        d = demos[n]
        both = ", ".join(f"{x['seed']}: " + ("yes" if x["constraint_1"] and x["constraint_2"] else
                                            "NO (" + x["error"].split(":")[0] + ")" if "error" in x else "NO")
                         for x in d)
        d0 = next((x for x in d if x["seed"] == 0), None)
        wall = f"{d0['wall_s']:.1f}" if d0 and d0.get("wall_s") else "-"
        rtf = f"{d0['duration_s'] / d0['cpu_s']:.2f}" if d0 and "duration_s" in d0 else "-"
        lines.append(f"| {n} | {both} | {wall} | {rtf} |")
    lines += ["", "| segments | condition | trials | c1 | c2 | both | time [s] | peak force M [N] | "
              "CPU per execution [s] | CPU real-time factor |", "|---|---|---|---|---|---|---|---|---|---|"]
    for n in counts:
        for condition in conditions:
            rs = [r for r in runs[n] if r["condition"] == condition]
            if not rs:
                continue
            res = [r["result"] for r in rs]
            cpu = mean(r.get("cpu_s", float("nan")) for r in rs)
            t = mean(x["time_s"] for x in res)
            lines.append(
                f"| {n} | {condition} | {len(rs)} | {sum(bool(x['constraint_1']) for x in res)} | "
                f"{sum(bool(x['constraint_2']) for x in res)} | {sum(bool(x['success']) for x in res)} | "
                f"{t:.1f} | {mean(x['peak_force_n'] for x in res):.1f} | {cpu:.1f} | {t / cpu:.2f} |")
    lines += ["", "Per seed (normal): both constraints / time [s] / peak force [N]", "",
              "| seed | " + " | ".join(f"N = {n}" for n in counts) + " |", "|---" * (len(counts) + 1) + "|"]
    by = {n: {r["seed"]: r["result"] for r in runs[n] if r["condition"] == "normal"} for n in counts}
    for seed in sorted(set().union(*[set(v) for v in by.values()])):
        cells = []
        for n in counts:
            x = by[n].get(seed)
            cells.append("-" if x is None else
                         f"{'yes' if x['success'] else 'no'} / {x['time_s']:.1f} / {x['peak_force_n']:.1f}")
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--counts", default="20,25,30,40")
    parser.add_argument("--demo-seeds", default="0,1,2")
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--conditions", default="normal,replay")
    parser.add_argument("--out", type=Path, default=Path("results/segments"))
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--reuse", action="append", default=[], metavar="N=DEMO:TRIALS")
    args = parser.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    conditions = args.conditions.split(",")
    reuse = {}
    for item in args.reuse:
        n, _, paths = item.partition("=")
        demo, _, lines = paths.partition(":")
        reuse[int(n)] = (Path(demo), Path(lines))
    demos, runs = {}, {}
    for n in counts:
        out = args.out / str(n)
        out.mkdir(parents=True, exist_ok=True)
        seeds = [int(s) for s in args.demo_seeds.split(",")]
        demos[n] = [record(n, s, out) for s in seeds]
        runs[n] = trials_of(n, out, conditions, args.trials, args.workers, reuse)
        print(tables(counts[:counts.index(n) + 1], demos, runs, conditions), flush=True)
    text = tables(counts, demos, runs, conditions)
    (args.out / "segments.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
