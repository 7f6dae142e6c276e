"""Parameter sweeps over any admittance (eqs. 1-3) or time-warp (eq. 4) parameter.

`run_sweep(demo, out, [("p_k", [500.0, 1000.0, 2000.0])])`: absolute values per parameter (the
command line's `--values 500,1000,x2` reads scale factors of the base condition's value: Table I,
or the time warp's defaults 1.2 / 0.2 / 10; `dlomimic.cli.text`). One or more parameters
span a full grid; every grid point runs the same N paired seeds. Writes `trials.jsonl`,
`sweep.csv` and `sweep.png` (a line plot for one parameter, heat maps for two) in `out/`.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import replace
from pathlib import Path
from typing import Sequence

from .._core import ParameterError
from .executors import TrialProgress, run_trials
from .stats import GroupSummary, summarize
from ..figures import plot_sweep
from .table2 import write_csv
from .trials import (ADMITTANCE_FIELDS, CONDITIONS, TIME_WARP_FIELDS, TrialFunction, TrialOptions, TrialSpec,
                     admittance_params, demo_digest, paired_specs,
                     run_execution_trial, split_overrides, time_warp)

__all__ = ["resolve_grid", "run_sweep", "plot_sweep"]


def resolve_grid(parameters: Sequence[tuple[str, Sequence[float]]], condition: str = "normal"
                 ) -> tuple[list[str], list[list[float]]]:
    """(names, absolute values per name) from [(name, [500.0, 1000.0, ...]), ...] (a factor of the
    condition's value: `value * dlomimic.experiments.trials.base_value(name, condition)`)."""
    if condition not in CONDITIONS:
        raise ParameterError(f"sweep condition must be one of {', '.join(CONDITIONS)}; got {condition!r}")
    if not 1 <= len(parameters) <= 2:
        raise ParameterError(f"a sweep takes one or two parameters (a line plot or a heat map); "
                             f"got {len(parameters)}")
    names, grids = [], []
    for name, values in parameters:
        if name not in ADMITTANCE_FIELDS + TIME_WARP_FIELDS:
            raise ParameterError(f"unknown sweep parameter {name!r}; valid: "
                                 f"{', '.join(ADMITTANCE_FIELDS + TIME_WARP_FIELDS)}")
        if name in names:
            raise ParameterError(f"sweep parameter {name!r} given twice")
        if not values:
            raise ParameterError(f"sweep parameter {name!r} has no values")
        numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)]
        if len(numbers) != len(values):
            raise ParameterError(f"sweep parameter {name!r}: every value must be a finite number, got {list(values)!r}")
        names.append(name)
        grids.append([float(v) for v in values])
    return names, grids


def run_sweep(demo: str | Path, out: str | Path, parameters: Sequence[tuple[str, Sequence[float]]], *,
              condition: str = "normal", trials: int = 5, workers: int = 1, scheduler: str | None = None,
              first_seed: int = 0, trial_function: TrialFunction = run_execution_trial,
              on_trial: TrialProgress | None = None, demo_sha256: str | None = None, options: TrialOptions = TrialOptions()
              ) -> tuple[list[str], list[list[float]], dict[tuple[float, ...], GroupSummary]]:
    """(names, grids, summaries by grid point); writes the files in `out`. options: the
    executions' (TrialOptions); a grid point's values override its admittance / time-warp ones;
    on_trial: `run_trials`' progress report."""
    names, grids = resolve_grid(parameters, condition)
    points = list(itertools.product(*grids))
    sha = demo_digest(demo) if demo_sha256 is None else demo_sha256
    specs_by_point: dict[tuple[float, ...], list[TrialSpec]] = {}
    for point in points:
        overrides = split_overrides(dict(zip(names, point)))
        control = replace(options.control, params={**(options.control.params or {}), **overrides["params"]},
                          time_warp={**(options.control.time_warp or {}), **overrides["time_warp"]})
        specs = paired_specs(demo, [condition], trials, first_seed=first_seed, demo_sha256=sha,
                             options=replace(options, control=control))
        try:  # validate every grid point before running anything (e.g. k_min > k after scaling)
            admittance_params(specs[0]), time_warp(specs[0])
        except ParameterError as error:
            raise ParameterError(f"sweep point {dict(zip(names, point))}: {error}") from None
        specs_by_point[point] = specs
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    all_specs = [s for specs in specs_by_point.values() for s in specs]
    records = {r["key"]: r for r in run_trials(all_specs, trial_function, cache=out / "trials.jsonl",
                                               workers=workers, scheduler=scheduler, on_trial=on_trial)}
    summaries = {}
    for point, specs in specs_by_point.items():
        label = ", ".join(f"{n}={v:g}" for n, v in zip(names, point))
        summaries[point] = summarize(label, [records[s.key]["result"] | {"seed": s.seed} for s in specs])
    write_csv(out / "sweep.csv", list(summaries.values()),
              [dict(zip(names, point)) | {"condition": condition} for point in summaries])
    plot_sweep(names, grids, summaries, out / "sweep.png", condition)
    return names, grids, summaries
