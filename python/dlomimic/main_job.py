"""The main job (`dlomimic run`, `make run`): the paper's experiment end to end, once.

1. record a virtual-operator demonstration (`dlomimic.simulation.operator.record_demonstration`) to
   OUT/demo.h5 (or use `--demo FILE`);
2. extract the plan (`dlomimic.extract_plan`) and draw Fig. 6 (OUT/fig6.png);
3. execute the plan once per condition (zero, normal, high) on ONE perturbation (`--seed`), each
   recorded to OUT/execution_<condition>.h5; the executions are independent, so they run in
   `workers` processes at once (default: one per condition, at most the machine's cores);
4. write OUT/table2.json with the results, the perturbation, the state sequence and the wall times
   of every stage (`dlomimic run` prints it as a small Table II: `format_summary`).

Each stage is logged (`logging.getLogger("dlomimic.main_job")`, INFO) as it ends; its progress
goes to a `JobHook` (the command line draws it as progress bars).

The recordings of an earlier run in OUT are refused before anything starts, unless `overwrite`
(`--overwrite`; `make run` passes it: it re-creates out/).
"""
from __future__ import annotations

import logging
import os
import time
from pathlib import Path

from .execution.options import CONDITIONS
from .strict_json import json_text

__all__ = ["main_job", "format_summary", "JobHook"]

log = logging.getLogger(__name__)


class JobHook:
    """An observer of the main job's progress; every method is optional."""

    def recording(self, t_s: float) -> None:
        """The demonstration is recorded up to robot time `t_s` [s]."""

    def recorded(self) -> None:
        """The demonstration is recorded."""

    def executions(self, done: int, total: int, workers: int) -> None:
        """`done` of the `total` executions have finished (in `workers` processes); called
        before the first and after each."""

    def session_hooks(self, condition: str) -> list:
        """`dlomimic.execution.session.SessionHook`s of the execution in `condition` when it runs in this
        process (workers 1)."""
        return []


def main_job(out: str | os.PathLike = "out", seed: int = 0, demo: str | os.PathLike | None = None,
             demo_seed: int = 0, conditions=CONDITIONS, hook: JobHook | None = None,
             perception: str = "vision", overwrite: bool = False, layout: str = "offset",
             workers: int | None = None) -> dict:
    """Runs the main job (see the module docstring); returns the summary written to table2.json.
    layout: the testbed layout of the recorded demonstration ("offset" or "inline"; ignored with
    `demo`, whose file holds its scene). workers: processes for the executions (None: one per
    condition, at most the cores; 1: in this process, one after the other); the results do not
    depend on it. hook: what is told of the progress (None: nothing)."""
    from .recording.demonstration import Demonstration
    from .recording.files import check_target
    from .experiments.executors import _cores, check_workers
    from .execution.perturbation import PerturbationModel
    from .plan import extract_plan, segments_to_json
    from .figures import plot_plan

    workers = check_workers(min(len(conditions), _cores()) if workers is None else workers)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for target in ([] if demo is not None else [out / "demo.h5"]) + [out / f"execution_{c}.h5" for c in conditions]:
        check_target(target, overwrite)
    hook = JobHook() if hook is None else hook
    wall = {}
    t0 = time.perf_counter()
    if demo is None:
        from .simulation.operator import record_demonstration

        demo = out / "demo.h5"
        recorded = record_demonstration(demo, seed=demo_seed, progress=hook.recording, overwrite=overwrite,
                                        layout=layout)
        hook.recorded()
        log.info("demonstration: %.1f s recorded in %.1f s wall, constraints %s -> %s", recorded.duration,
                 recorded.wall_time, recorded.constraints, demo)
    wall["demonstration"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    demonstration = Demonstration.load(demo)
    plan = extract_plan(demonstration)
    log.info("extracted state sequence: S = (%s)", ", ".join(plan.states()))
    plot_plan(demonstration, plan.segments, out / "fig6.png")
    wall["plan"] = time.perf_counter() - t1

    perturbation = PerturbationModel().draw(seed)
    log.info("perturbation (seed %d): dx = %+.2f mm, dy = %+.2f mm, dyaw = %+.3f mrad, tracking error <= %.0f mm, "
             "depth noise %.0f mm", seed, perturbation.dx * 1000, perturbation.dy * 1000, perturbation.dyaw * 1000,
             perturbation.tracking_error * 1000, perturbation.depth_noise * 1000)
    jobs = [(demo, condition, seed, perception, out / f"execution_{condition}.h5", overwrite) for condition in conditions]
    t2 = time.perf_counter()
    hook.executions(0, len(jobs), workers)
    if workers == 1:
        done = []
        for job in jobs:
            done.append(_execute(*job, hooks=hook.session_hooks(job[1])))
            hook.executions(len(done), len(jobs), workers)
    else:
        import concurrent.futures
        import multiprocessing

        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = [pool.submit(_execute, *job) for job in jobs]
            for finished, future in enumerate(concurrent.futures.as_completed(futures), 1):
                future.result()  # an error ends the job at once
                hook.executions(finished, len(jobs), workers)
            done = [future.result() for future in futures]
    results = [result for result, _ in done]
    for condition, (_, seconds) in zip(conditions, done):
        wall[f"execute_{condition}"] = seconds
    wall["executions"] = time.perf_counter() - t2

    wall["total"] = time.perf_counter() - t0
    summary = {
        "demonstration": str(demo),
        "demonstration_duration_s": demonstration.duration,
        "segments": segments_to_json(plan.segments),
        "perturbation": perturbation.__dict__,
        "perception": perception,
        "results": [r.to_dict() for r in results],
        "wall_time_s": wall,
        "workers": workers,
        "out": str(out),
    }
    (out / "table2.json").write_text(json_text(summary, indent=2))
    return summary


def format_summary(summary: dict) -> str:
    """The main job's summary as text: the state sequence, a small Table II (condition, time,
    constraint 1, constraint 2, stop reason) and where the files went."""
    states = ", ".join(f"{s['left']}_l {s['right']}_r" for s in summary["segments"])
    wall, workers, out = summary["wall_time_s"], summary["workers"], Path(summary["out"])
    p = summary["perturbation"]
    lines = [f"extracted state sequence: S = ({states})",
             f"perturbation: dx = {p['dx'] * 1000:+.2f} mm, dy = {p['dy'] * 1000:+.2f} mm, dyaw = "
             f"{p['dyaw'] * 1000:+.3f} mrad", "",
             "Table II (one trial per condition, same perturbation)",
             f"{'condition':<10} {'time':>8} {'constraint 1':>13} {'constraint 2':>13}  stop"]
    for r in summary["results"]:
        lines.append(f"{r['condition']:<10} {r['time_s']:>6.1f} s {'success' if r['constraint_1'] else 'fail':>13} "
                     f"{'success' if r['constraint_2'] else 'fail':>13}  {r['reason']}")
    lines += ["", f"fig. 6: {out / 'fig6.png'}; results: {out / 'table2.json'}; wall time {wall['total']:.0f} s "
                  f"(demonstration {wall['demonstration']:.0f} s, executions {wall['executions']:.0f} s "
                  f"in {workers} process{'es' if workers > 1 else ''})"]
    return "\n".join(lines)


def _execute(demo, condition: str, seed: int, perception: str, record: Path, overwrite: bool, hooks=()):
    """One recorded execution of the main job: (ExecutionResult, wall time [s]). Module-level so
    that a worker process can run it."""
    from .recording.demonstration import Demonstration
    from .execution.simulated import execute
    from .execution.options import RunOptions

    start = time.perf_counter()
    result = execute(Demonstration.load(demo), condition, seed,
                     run=RunOptions(perception=perception, record=record, overwrite=overwrite), hooks=hooks)
    return result, time.perf_counter() - start
