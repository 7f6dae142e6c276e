"""Experiments: many seeded trials of the autonomous execution, their statistics and figures.

- `trials`: `TrialSpec` (condition, seed, `TrialOptions`), paired seeds, the real trial function.
- `cache`: `TrialCache`, the crash-safe `trials.jsonl` that makes every run resumable.
- `executors`: `run_trials` in-process, on spawned local processes, or on a Dask cluster.
- `stats`: Wilson intervals, exact McNemar and Wilcoxon signed-rank tests, per-group summaries.
- `failures`: where a failing trial failed (one label per trial line).
- `bisection`: the grid of errors and the bisection over it (the tolerance and generalization studies').
- `table2`, `robustness`, `tolerance`, `sweep`: the studies (`dlomimic experiment ...`,
  `dlomimic.cli.experiment`); the tolerance study's units, report and files are
  `tolerance_units`, `tolerance_report` and `tolerance_files`.

Fig. 7 and the throughput figure are drawn by `dlomimic.figures`; trials per hour are measured by
`dlomimic.benchmarks.measure_throughput`.
"""
from .bisection import DEFAULT_GRID
from .cache import ExperimentError, TrialCache, TruncatedCacheWarning
from .executors import TrialsInterrupted, WorkersReducedWarning, check_workers, run_trials
from .robustness import DEFAULT_MAGNITUDES, plot_robustness, run_robustness
from .failures import failure_location
from .stats import (GroupSummary, InsertionSummary, RateSummary, WilcoxonResult, mcnemar_exact, summarize,
                    wilcoxon_signed_rank, wilson_interval)
from .sweep import plot_sweep, resolve_grid, run_sweep
from .table2 import format_table2, run_table2
from .tolerance import run_tolerance
from .tolerance_files import read_tolerance_report
from .tolerance_report import ToleranceReport, tolerance_report
from .trials import (ADMITTANCE_FIELDS, CONDITIONS, TABLE2_CONDITIONS, TIME_WARP_FIELDS, TrialOptions, TrialSpec,
                     admittance_params, paired_specs, run_execution_trial, time_warp)

__all__ = [
    "ExperimentError",
    "TrialCache",
    "TruncatedCacheWarning",
    "run_trials",
    "check_workers",
    "TrialsInterrupted",
    "WorkersReducedWarning",
    "DEFAULT_MAGNITUDES",
    "plot_robustness",
    "run_robustness",
    "GroupSummary",
    "InsertionSummary",
    "RateSummary",
    "summarize",
    "wilson_interval",
    "mcnemar_exact",
    "WilcoxonResult",
    "wilcoxon_signed_rank",
    "failure_location",
    "DEFAULT_GRID",
    "ToleranceReport",
    "read_tolerance_report",
    "run_tolerance",
    "tolerance_report",
    "plot_sweep",
    "resolve_grid",
    "run_sweep",
    "format_table2",
    "run_table2",
    "ADMITTANCE_FIELDS",
    "CONDITIONS",
    "TABLE2_CONDITIONS",
    "TIME_WARP_FIELDS",
    "TrialOptions",
    "TrialSpec",
    "admittance_params",
    "paired_specs",
    "run_execution_trial",
    "time_warp",
]
