#!/usr/bin/env python3
"""The tube's discretisation study (issue 10): outcome, time, peak force and cost against the
number of capsule segments, everything else of the scene unchanged.

    .venv/bin/python tools/segment_study.py [--counts 20,25,30,40] [--demo results/demo.h5]
        [--demo-seeds 0,1,2] [--trials 8] [--conditions normal,replay] [--out results/segments]
        [--reuse 25=docs/results/table2_offset_trials.jsonl]

Two parts, for each segment count N:
1. **Execution**: the plan of ONE demonstration (--demo, recorded with the default 25 segments) is
   executed in the scene with N segments (`execute(..., scene=...)`: the plan is poses, wrenches
   and arc lengths, so it does not depend on the discretisation) on the paired seeds 0 .. trials-1
   of --conditions, through the experiments' resumable trial cache OUT/N/executions/trials.jsonl.
   Outcome, time and peak force against N isolate the tube model from the operator.
   `--reuse N=TRIALS` starts count N's cache from committed lines of the same demonstration (the
   default scene's Table II for N = 25).
2. **Demonstration**: the virtual operator records its demonstrations (--demo-seeds) with N segments
   (`record_demonstration(..., scene_overrides={"tube_segments": N})`) into OUT/N/demo_seed<S>.h5,
   outcome and cost in OUT/N/demo_seed<S>.json (kept: a re-run records only what is missing). A
   demonstration that ends in a safety stop is an outcome too.
At the end it prints the Markdown tables of docs/performance.md's discretisation section and writes
them to OUT/segments.md. Each segment is a capsule of length L / N with a ball joint of stiffness
EI / (L / N) at each node (cpp/src/sim/scene.cpp), so the tube's bending stiffness, mass and length
do not depend on N.
"""
from __future__ import annotations

import argparse
import functools
import json
import shutil
import statistics
import time
from pathlib import Path

import dlomimic
from dlomimic.experiments.cache import TrialCache
from dlomimic.cli.progress import TrialBar
from dlomimic.experiments.table2 import run_table2
from dlomimic.simulation import simulator as sim
from dlomimic.recording import Demonstration
from dlomimic.execution.simulated import execute
from dlomimic.simulation.operator import record_demonstration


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


def segment_trial(n: int, spec) -> dict:
    """The experiments' trial (`run_execution_trial`) in the demonstration's scene with N segments."""
    from dlomimic.experiments.trials import normalize_result

    demo = Demonstration.load(spec.demo)
    scene = sim.SceneParams.from_dict(dict(demo.scene, tube_segments=n))
    result = execute(demo, spec.execution_condition, spec.seed, perturbation=spec.perturbation_model(),
                     control=spec.control_options(), run=spec.run_options(), scene=scene)
    return normalize_result(result.to_dict(), spec)


def trials_of(n: int, demo: Path, out: Path, conditions: list[str], trials: int, reuse: dict[int, Path]) -> list[dict]:
    """The paired trials of `demo`'s plan in the scene with N segments."""
    table = out / "executions"
    table.mkdir(parents=True, exist_ok=True)
    if n in reuse and not (table / "trials.jsonl").exists():
        shutil.copyfile(reuse[n], table / "trials.jsonl")
    with TrialBar("table2") as bar:
        run_table2(demo, table, trials=trials, conditions=conditions, on_trial=bar,
                   trial_function=functools.partial(segment_trial, n))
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
    parser.add_argument("--demo", type=Path, default=Path("results/demo.h5"))
    parser.add_argument("--demo-seeds", default="0,1,2")
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--conditions", default="normal,replay")
    parser.add_argument("--out", type=Path, default=Path("results/segments"))
    parser.add_argument("--reuse", action="append", default=[], metavar="N=TRIALS")
    parser.add_argument("--part", choices=("both", "executions", "demonstrations"), default="both")
    parser.add_argument("--cpu", metavar="N,N,...",
                        help="run nothing else: CPU seconds of execute(demo, normal, 0) with each count in turn, "
                        "in this one process (interleave the counts, e.g. 25,20,30,25,20)")
    parser.add_argument("--report", action="store_true",
                        help="run nothing: the tables of what the caches and summaries hold")
    args = parser.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    conditions = args.conditions.split(",")
    seeds = [int(s) for s in args.demo_seeds.split(",")] if args.demo_seeds else []
    reuse = {int(n): Path(path) for n, _, path in (item.partition("=") for item in args.reuse)}
    demos = {n: [] for n in counts}
    runs = {n: [] for n in counts}
    if args.cpu:
        demo = Demonstration.load(args.demo)
        for n in (int(c) for c in args.cpu.split(",")):
            scene = sim.SceneParams.from_dict(dict(demo.scene, tube_segments=n))
            start = time.process_time()
            result = execute(demo, "normal", 0, scene=scene)
            print(json.dumps({"segments": n, "cpu_s": round(time.process_time() - start, 1),
                              "robot_s": round(result.time_s, 1), "both": bool(result.constraint_1 and result.constraint_2),
                              "peak_force_n": round(result.peak_force, 1)}), flush=True)
        return
    if args.report:
        for n in counts:
            cache = args.out / str(n) / "executions" / "trials.jsonl"
            runs[n] = [r for r in (TrialCache(cache).records.values() if cache.exists() else [])
                       if r["condition"] in conditions and r["seed"] < args.trials]
            demos[n] = [json.loads(p.read_text()) for p in sorted((args.out / str(n)).glob("demo_seed*.json"))]
        print(tables(counts, demos, runs, conditions))
        return
    for n in counts:  # the executions first: they are what decides the default
        if args.part != "demonstrations":
            runs[n] = trials_of(n, args.demo, args.out / str(n), conditions, args.trials, reuse)
            print(tables(counts, demos, runs, conditions), flush=True)
    for n in counts:
        if args.part != "executions":
            (args.out / str(n)).mkdir(parents=True, exist_ok=True)
            demos[n] = [record(n, s, args.out / str(n)) for s in seeds]
    text = tables(counts, demos, runs, conditions)
    (args.out / "segments.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
