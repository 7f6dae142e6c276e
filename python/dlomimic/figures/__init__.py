"""Every figure of the project (matplotlib, Agg backend, PNG: no display needed).
Each function returns its matplotlib Figure (its series readable from the artists) and writes it
to a PNG file when given a path.

- `plot_plan`: paper Fig. 6 from a demonstration (grasp sequence and extracted states);
- `plot_fig7`: paper Fig. 7 from recorded executions (`read_primitive_log`: what it reads,
  `dlomimic.figures.execution`);
- `plot_benchmark`: trials per hour against the number of workers (`dlomimic.benchmarks`);
- `plot_grasp_sequence`: the grasped intervals per arm and the force of a recording
  (`dlomimic inspect`, `dlomimic.recording.inspection`);
- `plot_robustness`, `plot_sweep`: the robustness study and the parameter sweeps
  (`dlomimic.experiments.robustness`, `.sweep`, GroupSummary values of `.stats`);
- `plot_tolerance`: the tolerance study's curves, one panel per direction
  (`dlomimic.experiments.tolerance`, a `ToleranceReport` of `.tolerance_report`);
- `plot_generalize`: the generalization study, success against each property, one panel each
  (`dlomimic.experiments.generalize`).
"""
from .backend import pyplot
from .execution import plot_fig7, plot_grasp_sequence, plot_plan, read_primitive_log
from .studies import plot_benchmark, plot_generalize, plot_robustness, plot_sweep, plot_tolerance

__all__ = ["pyplot", "plot_plan", "read_primitive_log", "plot_fig7", "plot_benchmark", "plot_grasp_sequence",
           "plot_robustness", "plot_sweep", "plot_tolerance", "plot_generalize"]
