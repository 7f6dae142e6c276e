"""Throughput of the executors: trials per hour with 1, 2, ... local worker processes."""
from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path
from typing import Sequence

from .executors import run_trials
from .figures import plot_benchmark
from .trials import TrialFunction, paired_specs, run_execution_trial

__all__ = ["measure_throughput"]


def measure_throughput(demo: str | Path, out: str | Path, *, trials: int = 2, worker_counts: Sequence[int] = (1, 2),
                       condition: str = "normal", first_seed: int = 0,
                       trial_function: TrialFunction = run_execution_trial, perception: str | None = None) -> dict:
    """Run the same `trials` trials (no cache) once per worker count; the wall time includes starting
    the worker processes. Also reports the mean CPU time per trial and the speed-up it implies on
    idle cores (`cpu_bound_speedup_*`), and the load average (the wall-clock figures are only
    meaningful on an otherwise idle machine). Writes benchmark.json and benchmark.png in `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs = paired_specs(demo, [condition], trials, first_seed=first_seed, perception=perception)
    figures: dict = {"trial_function": f"{trial_function.__module__}.{trial_function.__qualname__}",
                     "trials": trials, "condition": condition, "cpus": os.cpu_count(),
                     "machine": f"{platform.node()} {platform.machine()}"}
    rates = {}
    for workers in worker_counts:
        start = time.perf_counter()
        records = run_trials(specs, trial_function, workers=workers, progress=False)
        wall = time.perf_counter() - start
        rates[workers] = trials / wall * 3600.0
        figures[f"wall_s_{workers}_workers"] = wall
        figures[f"trials_per_hour_{workers}_workers"] = rates[workers]
        figures[f"mean_trial_s_{workers}_workers"] = sum(r["wall_s"] for r in records) / len(records)
        figures[f"mean_trial_cpu_s_{workers}_workers"] = sum(r["cpu_s"] for r in records) / len(records)
    base = min(rates)
    for workers in rates:
        figures[f"speedup_{workers}_workers"] = rates[workers] / rates[base]
        # What the speed-up would be on idle cores: W workers, each as fast as its CPU time allows
        # (on a shared machine the wall clock also counts other users' processes).
        figures[f"cpu_bound_speedup_{workers}_workers"] = (
            workers * figures[f"mean_trial_cpu_s_{base}_workers"] / figures[f"mean_trial_cpu_s_{workers}_workers"])
    try:
        figures["load_average_1min"] = os.getloadavg()[0]
    except OSError:
        pass
    (out / "benchmark.json").write_text(json.dumps(figures, indent=2))
    plot_benchmark(rates, out / "benchmark.png", f"{figures['trial_function']}, {trials} trials")
    return figures
