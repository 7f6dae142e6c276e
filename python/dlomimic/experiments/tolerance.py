"""Tolerance study: per condition, seed and sign, the largest base error that still inserts both
constraints, found by bisection on a grid of errors (docs/experiments.md, "Tolerance study").

A unit is (variant, seed, direction): a variant is a condition with its execution options (the
compliant phases, the passivity, ...), the direction "x+" or "x-" (the base moved towards / away
from the testbed, across the walls; any of `ERROR_DIRECTIONS` is accepted). Its trial at grid
error r is the ordinary trial `paired_specs(..., base_error=r, error_direction=direction)`: the
same TrialSpec and cache key as `experiment robustness` at that magnitude, so the two tools share
one `trials.jsonl` and resume from each other's lines.

**Monotonicity assumption**: for a fixed seed (the same dyaw, tracking error and depth noise, the
base error only scaled), success is monotone in r: a unit inserts at every grid error up to its
tolerance and at none beyond. Then the tolerance is found by bisection over the grid indices
(`bisection`: at most 5 probes per unit for the default 17 points, against 17 for the whole
grid). The bisection alone never sees the assumption violated (it probes above its last success
and below its last failure only); every other trial of the unit in the cache (a robustness run at
other magnitudes, off-grid ones included) is checked against it, and each violation is reported:
a failure at some error with a success at a larger one.

Rounds: every round submits the next missing probe of every unfinished unit to the executor at
once (so all workers stay busy), stores each result as it comes (the cache) and resumes from the
cache after a kill. The report (`tolerance_report`) only reads trial lines: it replays every
unit's bisection on the cached outcomes, so `experiment tolerance-report` redraws the files from
the committed lines with no execution.

This module runs the study (`run_tolerance`). The grid and the bisection live in `bisection`, the
units in `tolerance_units`, the report in `tolerance_report`, its files and their reader in
`tolerance_files`.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Sequence

from .._core import ParameterError
from .bisection import DEFAULT_GRID, Bisection, check_grid
from .cache import TrialCache
from .executors import TrialProgress, run_trials
from .failures import succeeded
from .tolerance_files import write_tolerance_files
from .tolerance_report import ToleranceReport, _duration, tolerance_report
from .tolerance_units import DEFAULT_DIRECTIONS, _check_directions
from .trials import (TABLE2_CONDITIONS, TrialFunction, TrialOptions, TrialSpec, demo_digest, paired_specs,
                     run_execution_trial)

__all__ = ["run_tolerance"]


def run_tolerance(demo: str | Path, out: str | Path, *, grid: Sequence[float] = DEFAULT_GRID,
                  directions: Sequence[str] = DEFAULT_DIRECTIONS, conditions: Sequence[str] = TABLE2_CONDITIONS,
                  trials: int = 20, first_seed: int = 0, workers: int = 1, scheduler: str | None = None,
                  trial_function: TrialFunction = run_execution_trial, on_trial: TrialProgress | None = None,
                  demo_sha256: str | None = None, options: TrialOptions = TrialOptions()) -> "ToleranceReport":
    """Run (or resume) the bisections of every condition x seed x direction and write the files
    (`write_tolerance_files`) in `out`, on `grid` (on DEFAULT_GRID for a one-point grid, which
    probes each unit once); returns the report over every unit in its trials.jsonl.
    options: the executions' (TrialOptions; its base error is the study's: the paper's in
    `options`); admittance / time-warp overrides (options.control.params, .time_warp) apply to
    every condition, not with replay. on_trial(done, total, record): the probes done and the most
    the bisections may need in all, after every round (record None) and every probe that finished."""
    grid = check_grid(grid)
    directions = _check_directions(directions)
    control = options.control
    if (control.params or control.time_warp) and "replay" in conditions:
        raise ParameterError("admittance / time-warp overrides (params, time_warp, --param) do not apply to the "
                             "replay, which has no admittance; leave replay out of the conditions")
    options.check_paper_base_error("the tolerance study")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256

    def spec_at(condition: str, seed: int, direction: str, index: int) -> TrialSpec:
        return paired_specs(demo, [condition], 1, first_seed=seed, demo_sha256=sha,
                            options=options.at_base_error(grid[index], direction))[0]

    paired_specs(demo, conditions, trials, first_seed=first_seed, demo_sha256=sha)  # checks trials, conditions
    units = [(c, first_seed + i, d) for i in range(trials) for d in directions for c in conditions]
    bisections = {unit: Bisection(len(grid)) for unit in units}
    cache = TrialCache(out / "trials.jsonl")
    started, executed = time.perf_counter(), 0
    while True:
        pending: dict[str, tuple] = {}
        for unit, bisection in bisections.items():
            while (index := bisection.next_index()) is not None:
                spec = spec_at(*unit, index)
                record = cache.get(spec.key)
                if record is None:
                    pending[spec.key] = (unit, index, spec)
                    break
                bisection.record(index, succeeded(record["result"]))
        done = sum(len(b.probes) for b in bisections.values())
        total = done + sum(b.remaining for b in bisections.values())
        if on_trial is not None:
            on_trial(done, total, None)
        if not pending:
            break

        def probed(finished: int, _: int, record, done=done, total=total) -> None:
            if record is not None:  # this round's probes count on from the rounds before
                on_trial(done + finished, total, record)

        records = run_trials([spec for _, _, spec in pending.values()], trial_function, cache=cache,
                             workers=workers, scheduler=scheduler, on_trial=None if on_trial is None else probed)
        executed += len(pending)
        for record in records:
            unit, index, _ = pending[record["key"]]
            bisections[unit].record(index, succeeded(record["result"]))
    # A one-point run (a probe at one error) is reported on the default grid, the study's.
    report = tolerance_report(cache.records.values(), grid if len(grid) > 1 else DEFAULT_GRID, directions,
                              demo_sha256=sha)
    report.run_info = {"this run: executions": executed, "this run: wall time": _duration(time.perf_counter() - started),
                       "executor": scheduler if scheduler else f"{workers} local process(es)"}
    write_tolerance_files(report, out)
    return report
