"""`dlomimic bench execution` and `dlomimic experiment benchmark`: one full autonomous execution,
profiled (optionally against the build of another git revision, `revisions`), the demonstration
it executes, and the trials per hour of the experiment executors with 1, 2, ... workers."""
from __future__ import annotations

import json
import logging
import os
import platform
import time
from pathlib import Path
from typing import Sequence

from .revisions import compare_figures

log = logging.getLogger(__name__)

#: The README's Results use this demonstration; `bench execution` records it there when missing.
DEFAULT_DEMO = "results/demo.h5"


def ensure_demo(path: str | None) -> str:
    """The demonstration to execute: `path`, or DEFAULT_DEMO, recorded (seed 0) if it is missing."""
    import sys

    demo = path or DEFAULT_DEMO
    if not os.path.exists(demo):
        if path is not None:
            raise FileNotFoundError(f"no demonstration at {path!r}")
        from ..simulation.operator import record_demonstration

        os.makedirs(os.path.dirname(demo) or ".", exist_ok=True)
        log.info("recording the seed-0 virtual-operator demonstration to %s ...", demo)
        record_demonstration(demo, seed=0)
    return demo


def execution_profile(demo: str, condition: str = "normal", seed: int = 0, perception: str = "vision",
                      record: bool = False) -> dict:
    """One full execution of `demo` (the seed-0 virtual-operator demonstration by default), with
    MuJoCo's stage timers on: robot time, wall time, real-time factor, CPU seconds and the share of
    the wall time of each part (ExecutionResult.timing). record: the execution is recorded (to a
    temporary file, its size reported), as `execute --record` does."""
    import tempfile

    from ..simulation import simulator as sim
    from ..execution.simulated import execute
    from ..execution.options import RunOptions

    sim.enable_stage_timers(True)
    folder = tempfile.TemporaryDirectory()
    path = os.path.join(folder.name, "execution.h5") if record else None
    try:
        cpu0 = time.process_time()
        result = execute(demo, condition, seed, run=RunOptions(perception=perception, record=path))
        cpu = time.process_time() - cpu0
        recorded = None
        if record:
            import h5py

            with h5py.File(path) as f:
                recorded = {"file_mb": os.path.getsize(path) / 1e6, "samples": int(f["t"].shape[0]),
                            "sim_state_samples": int(f["sim_state/t"].shape[0]) if "sim_state" in f else 0,
                            "sim_state_mb": (sum(f[f"sim_state/{k}"].id.get_storage_size() for k in f["sim_state"])
                                             / 1e6 if "sim_state" in f else 0.0)}
    finally:
        sim.enable_stage_timers(False)
        folder.cleanup()
    t = result.timing
    wall = t["wall_s"]
    parts = {"physics": t["physics_s"], "control_ik": t["control_s"], "sensing": t["sense_s"],
             "task_runner": t["runner_s"], "vision": t["vision_s"], "recording": t["recording_s"],
             "python": t["python_s"]}
    stages = t.get("mujoco_stages_s", {})
    accounted = sum(v for k, v in stages.items() if "/" not in k)
    physics_stages = {k: v for k, v in stages.items()}
    physics_stages["integration_and_checks"] = t["physics_s"] - accounted
    vision = t["vision_per_grasp"]
    return {
        "demonstration": demo,
        "condition": condition,
        "seed": seed,
        "perception": perception,
        "outcome": {"reason": result.reason.name, "constraint_1": result.constraint_1,
                    "constraint_2": result.constraint_2, "peak_force": result.peak_force},
        **({"recorded": recorded} if record else {}),
        "robot_time_s": result.time_s,
        "wall_time_s": wall,
        "real_time_factor": result.time_s / wall,
        "cpu_s": cpu,
        "us_per_cycle": 1e6 * wall / max(1, t["cycles"]),
        "parts_s": parts,
        "parts_share": {k: v / wall for k, v in parts.items()},
        "physics_stages_s": physics_stages,
        "physics_stages_share_of_physics": {k: v / t["physics_s"] for k, v in physics_stages.items()},
        "vision": {"grasps": len(vision), "total_s": t["vision_s"],
                   "capture_s_per_grasp": [v.get("capture_s") for v in vision],
                   "detect_s_per_grasp": [v.get("detect_s") for v in vision]},
        "contacts_mean": t["contacts_mean"],
        "constraint_rows_mean": t["constraint_rows_mean"],
        "solver_iterations_mean": t["solver_iterations_mean"],
    }


def execution_figures(demo: str | None = None, condition: str = "normal", seed: int = 0,
                      perception: str = "vision", compare: str | None = None, repeats: int = 2,
                      record: bool = False) -> dict:
    """`execution_profile` of `demo` (DEFAULT_DEMO, recorded if missing, for None); with `compare`
    (a git revision) also `compare_figures` against that revision's build; `record`: every
    execution is recorded, as with `execute --record`."""
    demo = ensure_demo(demo)
    figures = execution_profile(demo, condition, seed, perception, record)
    if compare:
        figures["compare"] = compare_figures(compare, demo, condition, seed, perception, repeats, record)
    return figures


def measure_throughput(demo: str | Path, out: str | Path, *, trials: int = 2, worker_counts: Sequence[int] = (1, 2),
                       condition: str = "normal", first_seed: int = 0, trial_function=None,
                       options=None) -> dict:
    """Run the same `trials` trials (no cache) once per worker count; the wall time includes starting
    the worker processes. Also reports the mean CPU time per trial and the speed-up it implies on
    idle cores (`cpu_bound_speedup_*`), and the load average (the wall-clock figures are only
    meaningful on an otherwise idle machine). Writes benchmark.json and benchmark.png in `out`.
    trial_function: the experiments' trial function (default: the simulation,
    `dlomimic.experiments.run_execution_trial`); options: the executions' (a TrialOptions; None:
    the paper's)."""
    from ..experiments.executors import run_trials
    from ..experiments.trials import TrialOptions, paired_specs, run_execution_trial
    from ..figures import plot_benchmark

    trial_function = run_execution_trial if trial_function is None else trial_function
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs = paired_specs(demo, [condition], trials, first_seed=first_seed,
                         options=TrialOptions() if options is None else options)
    figures: dict = {"trial_function": f"{trial_function.__module__}.{trial_function.__qualname__}",
                     "trials": trials, "condition": condition, "cpus": os.cpu_count(),
                     "machine": f"{platform.node()} {platform.machine()}"}
    rates = {}
    for workers in worker_counts:
        start = time.perf_counter()
        records = run_trials(specs, trial_function, workers=workers)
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
