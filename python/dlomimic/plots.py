"""Every figure of the project, in one place (matplotlib, Agg backend, PNG: no display needed).
Each function returns its matplotlib Figure (its series readable from the artists) and writes it
to a PNG file when given a path.

- `plot_plan`: paper Fig. 6 from a demonstration (grasp sequence and extracted states);
- `plot_fig7`: paper Fig. 7 from recorded executions (`read_primitive_log`);
- `plot_benchmark`: trials per hour against the number of workers (`dlomimic.bench`);
- `plot_grasp_sequence`: the grasped intervals per arm and the force of a recording
  (`dlomimic inspect`, `dlomimic.recording.inspection`);
- `plot_robustness`, `plot_sweep`: the robustness study and the parameter sweeps
  (`dlomimic.experiments.robustness`, `.sweep`, GroupSummary values of `.stats`);
- `plot_tolerance`: the tolerance study's curves, one panel per direction
  (`dlomimic.experiments.tolerance`);
- `plot_generalize`: the generalization study, success against each property, one panel each
  (`dlomimic.experiments.generalize`).

Fig. 7 reads the first haptic primitive of an execution file written by
`execute(..., run=RunOptions(record=path))`: group `/primitives/0000` (attr `arm`) with the
HapticPrimitive log columns `time tau e e_norm m d k` (or under `/primitives/0000/log/`) and either
`pose_d`/`pose` (n, 7) [m] and `wrench_d`/`wrench` (n, 6) [N, Nm] on the log's time axis, or
nothing else: then they are rebuilt from the recorded arm streams and the demonstration's plan
(`read_primitive_log`).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from ._core import ParameterError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .experiments.stats import GroupSummary

__all__ = ["pyplot", "plot_plan", "read_primitive_log", "plot_fig7", "plot_benchmark", "plot_grasp_sequence",
           "plot_robustness", "plot_sweep", "plot_tolerance", "plot_generalize"]

#: Vertical order of the primitives in the state plot (paper Fig. 6, bottom).
STATE_LEVELS = {"I": 0, "G": 1, "S": 2, "M": 3}


def plot_plan(demo, segments, path: str | os.PathLike | None = None) -> Figure:
    """Paper Fig. 6: the grasp sequence (top: grasp point y [m] of each arm over time) and the
    extracted states (bottom), left arm solid, right arm dashed. Returns the Figure; writes it to
    `path` (PNG) when given."""
    plt = pyplot()

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 5), constrained_layout=True)
    t = demo.t
    top.plot(t, demo.left.grasp_point, "k-", label="left")
    top.plot(t, demo.right.grasp_point, "k--", label="right")
    top.set_ylabel("grasp point y [m]")
    top.set_title("grasping sequence")
    top.legend(loc="upper right")
    for arm, style in (("left", "k-"), ("right", "k--")):
        times = [s.start for s in segments] + [segments[-1].end]
        levels = [STATE_LEVELS[getattr(s, arm)] for s in segments]
        bottom.step(times, levels + levels[-1:], style, where="post", label=arm)
    bottom.set_yticks(list(STATE_LEVELS.values()), list(STATE_LEVELS.keys()))
    bottom.set_ylim(-0.4, 3.4)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("state")
    bottom.set_title("extracted states")
    bottom.legend(loc="upper right")
    bottom.set_xlim(float(np.min(t)), float(np.max(t)))
    return _finish(plt, fig, path, dpi=100)


_SIGNALS = ("time", "pose_d", "pose", "wrench_d", "wrench")
_LOG = ("time", "tau", "e", "e_norm", "m", "d", "k")
#: The energy account's columns (docs/control.md), in records made since the account exists.
_ENERGY = ("storage", "power_port", "power_reference", "power_dissipated", "power_gain", "power_numerical", "tank")


def _finish(plt, figure: Figure, path, *, dpi: int, tight: bool = False) -> Figure:
    """Writes `figure` to `path` (PNG) unless path is None, releases it from pyplot's registry (the
    artists and their data stay readable) and returns it."""
    if tight:
        figure.tight_layout()
    if path is not None:
        figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return figure


def pyplot():
    """matplotlib.pyplot, on the non-interactive Agg backend unless pyplot is already in use (a
    notebook keeps its inline backend); the plot functions return their Figure and write it to a
    file when given a path."""
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def read_primitive_log(path: str | Path, index: int = 0, demo=None) -> dict[str, np.ndarray | str]:
    """The signals of haptic primitive `index` of an execution file: time, pose_d, pose, wrench_d,
    wrench, and `log` (a dict of the HapticPrimitive log columns), plus `arm`.

    A record that stores only the log (and `arm`) is completed from the rest of the file and the
    demonstration `demo` (path or Demonstration): desired = reference chunk `index` of the runner's
    task plan (`dlomimic.execution.task_plan.to_task_plan`) sampled at the log's tau; actual = the recorded
    `<arm>/pose` and `<arm>/wrench` streams interpolated at the log's time."""
    import h5py

    name = f"primitives/{index:04d}"
    try:
        stream = h5py.File(path, "r")
    except OSError as error:
        raise ParameterError(f"cannot open the execution record {str(path)!r}: {error}") from None
    with stream:
        if name not in stream:
            available = sorted(stream["primitives"].keys()) if "primitives" in stream else []
            raise ParameterError(f"{path}: no group /{name} (haptic primitives recorded: {available or 'none'})")
        group = stream[name]
        source = group["log"] if "log" in group else group
        missing = [s for s in _LOG if s not in source and not (s == "time" and "time" in group)]
        if missing:
            raise ParameterError(f"{path}: /{name} lacks the log columns {missing}; has {sorted(source.keys())}")
        log = {s: np.asarray(source[s] if s in source else group[s]) for s in _LOG}
        log |= {s: np.asarray(source[s]) for s in _ENERGY if s in source}
        arm = str(group.attrs.get("arm", "?"))
        offset = np.asarray(group.attrs.get("reference_offset", np.zeros(3)), float)
        out: dict = {"log": log, "arm": arm}
        if all(s in group for s in _SIGNALS):
            out |= {s: np.asarray(group[s]) for s in _SIGNALS}
            return out
        if arm not in ("left", "right") or "t" not in stream or f"{arm}/pose" not in stream:
            raise ParameterError(f"{path}: /{name} has no {', '.join(_SIGNALS[1:])} and the file has no "
                                 f"'t' and '{arm}/pose' streams to rebuild them from (attr arm={arm!r})")
        t = np.asarray(stream["t"])
        recorded = {s: np.asarray(stream[f"{arm}/{s}"]) for s in ("pose", "wrench")}
    if demo is None:
        raise ParameterError(f"{path}: /{name} stores only the log; pass the demonstration (demo=...) to rebuild "
                             "the desired trajectory")
    from .recording.demonstration import Demonstration
    from .plan import extract_plan
    from .execution.task_plan import to_task_plan

    # The runner's own chunking (one chunk per Manipulate segment, in plan order): chunk `index` is
    # exactly the reference the HapticPrimitive of /primitives/<index> tracked.
    task = to_task_plan(extract_plan(demo if isinstance(demo, Demonstration) else Demonstration.load(demo)))
    if index >= task.n_chunks:
        raise ParameterError(f"the plan has {task.n_chunks} Manipulate chunks; asked for chunk {index}")
    reference = task.chunk(index)
    samples = [reference.sample(float(tau)) for tau in log["tau"]]
    out["time"] = log["time"]
    out["pose_d"] = np.array([pose for pose, _ in samples])
    out["pose_d"][:, :3] += offset  # the reference registration's (TaskRunnerParams.register_references)
    out["wrench_d"] = np.array([wrench for _, wrench in samples])
    for signal, data in recorded.items():
        out[signal] = np.column_stack([np.interp(log["time"], t, data[:, j]) for j in range(data.shape[1])])
    return out


def plot_fig7(records: Mapping[str, str | Path], path: str | Path | None = None, index: int = 0, demo=None,
              energy: bool = False) -> Figure:
    """Fig. 7 for each condition (columns, e.g. {"normal": file, "zero": file}): (a) y and (b) z
    position, desired dashed vs actual solid; (c) y and (d) z force; (e) m, d, k along the error.
    energy=True adds (f) the storage S and the tank [J] and (g) the power of the gain variation
    [W] beside the dissipated power (docs/control.md); the records must hold those log columns.
    Returns the Figure (axes[row, column] in `figure.axes` order: row-major, then the twin axes);
    writes it to `path` (PNG) when given."""
    plt = pyplot()
    columns = list(records.items())
    if not columns:
        raise ParameterError("plot_fig7 needs at least one recorded execution")
    rows = 7 if energy else 5
    figure, axes = plt.subplots(rows, len(columns), figsize=(5.5 * len(columns), 2.4 * rows), sharex="col",
                                squeeze=False)
    for column, (condition, record) in enumerate(columns):
        data = read_primitive_log(record, index, demo)
        t = data["time"] - data["time"][0]
        panels = ((0, "pose", 1, "y [m]"), (1, "pose", 2, "z [m]"),
                  (2, "wrench", 1, "f_y [N]"), (3, "wrench", 2, "f_z [N]"))
        for row, signal, axis_index, label in panels:
            axis = axes[row, column]
            axis.plot(t, data[f"{signal}_d"][:, axis_index], "--", label="desired (demonstration)")
            axis.plot(t, data[signal][:, axis_index], "-", label="actual")
            axis.set_ylabel(label)
            axis.grid(alpha=0.3)
        axes[0, column].set_title(f"{condition}: first haptic primitive ({data['arm']} arm)")
        axes[0, column].legend(fontsize=8)
        log = data["log"]
        tl = log["time"] - data["time"][0]
        gains = axes[4, column]
        gains.plot(tl, log["d"], label="d [Ns/m]")
        gains.plot(tl, log["k"], label="k [N/m]")
        gains.set_ylabel("d, k along e")
        mass = gains.twinx()
        mass.plot(tl, log["m"], color="C3", label="m [kg]")
        mass.set_ylabel("m [kg]")
        handles = gains.get_legend_handles_labels()[0] + mass.get_legend_handles_labels()[0]
        gains.legend(handles, [h.get_label() for h in handles], fontsize=8, loc="upper left")
        gains.grid(alpha=0.3)
        if energy:
            _plot_energy(axes[5, column], axes[6, column], tl, log, record)
        axes[rows - 1, column].set_xlabel("time since the primitive started [s]")
    return _finish(plt, figure, path, dpi=110, tight=True)


def _plot_energy(storage_axis, power_axis, t, log, record) -> None:
    missing = [s for s in _ENERGY if s not in log]
    if missing:
        raise ParameterError(f"{record}: the haptic log lacks the energy columns {missing} (recorded before the "
                             "energy account existed?)")
    storage_axis.plot(t, log["storage"], label="storage S [J]")
    start = log["storage"][0]
    if np.all(np.isfinite(log["tank"])):
        storage_axis.plot(t, log["tank"], label="tank T [J]")
        storage_axis.plot(t, log["storage"] + log["tank"], ":", label="S + T [J]")
        start += log["tank"][0]
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.001))
    supplied = np.cumsum(dt * (log["power_port"] + log["power_reference"]))
    label = "S(0) + T(0) + supplied work [J]" if np.all(np.isfinite(log["tank"])) else "S(0) + supplied work [J]"
    storage_axis.plot(t, start + supplied, "--", lw=0.8, label=label)
    storage_axis.set_ylabel("energy [J]")
    storage_axis.legend(fontsize=7, loc="upper left")
    storage_axis.grid(alpha=0.3)
    power_axis.plot(t, log["power_gain"], color="C3", label="gain variation 1/2 u'M'u [W]")
    power_axis.set_ylabel("gain power [W]")
    dissipated = power_axis.twinx()
    dissipated.plot(t, log["power_dissipated"], color="C2", lw=0.8, alpha=0.7, label="dissipated u'Du [W]")
    dissipated.set_ylabel("dissipated [W]")
    handles = power_axis.get_legend_handles_labels()[0] + dissipated.get_legend_handles_labels()[0]
    power_axis.legend(handles, [h.get_label() for h in handles], fontsize=7, loc="upper left")
    power_axis.grid(alpha=0.3)


def plot_benchmark(rates: Mapping[int, float], path: str | Path | None, label: str) -> Figure:
    """Bar chart of trials per hour against the number of workers, with the speed-up over 1.
    Returns the Figure; writes it to `path` (PNG) unless None."""
    plt = pyplot()
    workers = sorted(rates)
    figure, axis = plt.subplots(figsize=(5, 3.5))
    bars = axis.bar([str(w) for w in workers], [rates[w] for w in workers])
    for bar, w in zip(bars, workers):
        axis.annotate(f"{rates[w]:.3g}/h (x{rates[w] / rates[workers[0]]:.2f})",
                      (bar.get_x() + bar.get_width() / 2, bar.get_height()), ha="center", va="bottom")
    axis.set_ylim(0, 1.18 * max(rates.values()))
    axis.set_xlabel("local worker processes")
    axis.set_ylabel("trials per hour")
    axis.set_title(label, fontsize=9)
    return _finish(plt, figure, path, dpi=110, tight=True)


def plot_grasp_sequence(summary, t: np.ndarray, force: Mapping[str, np.ndarray],
                        path: str | Path | None = None) -> Figure:
    """The grasping sequence of a recording (`dlomimic inspect --plot`): top, a Gantt row per arm
    with a bar per holding run labelled with its arc length [m] (a run held to the end reaches the
    last sample); bottom, |f| [N] per arm over time with each arm's peak marked.
    summary: a `dlomimic.recording.inspection.RecordingSummary`; t (T,) [s]; force {arm: (T,) |f| [N]}.
    Returns the Figure; writes it to `path` (PNG) when given."""
    plt = pyplot()
    figure, (gantt, forces) = plt.subplots(2, 1, sharex=True, figsize=(9, 4.8), gridspec_kw={"height_ratios": [1, 1.4]},
                                          constrained_layout=True)
    end = float(t[-1]) if len(t) else 0.0
    rows = {"left": 1, "right": 0}
    for arm, row in rows.items():
        color = "C0" if arm == "left" else "C1"
        for start, stop, arc_length in summary.arms[arm].grasps:
            stop = end if stop is None else stop
            gantt.broken_barh([(start, stop - start)], (row - 0.35, 0.7), facecolors=color, alpha=0.8)
            gantt.text(0.5 * (start + stop), row, f"s = {arc_length:.3f} m", ha="center", va="center", fontsize=8,
                       color="white")
        forces.plot(t, force[arm], color=color, lw=0.8, label=f"{arm} |f|")
        peak = summary.arms[arm]
        forces.plot([peak.peak_force_t], [peak.peak_force], "v", color=color,
                    label=f"{arm} peak {peak.peak_force:.1f} N")
    gantt.set_yticks(list(rows.values()), list(rows.keys()))
    gantt.set_ylim(-0.6, 1.6)
    gantt.set_title(f"grasping sequence: {Path(summary.path).name} ({summary.kind})")
    gantt.grid(axis="x", alpha=0.3)
    forces.set_ylabel("|f| [N]")
    forces.set_xlabel("t [s]")
    forces.legend(fontsize=8, loc="upper right")
    forces.grid(alpha=0.3)
    if len(t):
        forces.set_xlim(float(t[0]), end)
    return _finish(plt, figure, path, dpi=100)


#: The x axis of the robustness figure per error direction (`Perturbation.from_seed`).
ROBUSTNESS_X_LABELS = {"radial": "base position error magnitude, random heading [mm]",
                       "x": "base position error across the constraint walls (x) [mm]",
                       "y": "base position error along the tube (y) [mm]",
                       "box": "bound r of the base error, dx, dy ~ U(-r, r) [mm]",
                       "x+": "base moved towards the testbed, across the walls (+x) [mm]",
                       "x-": "base moved away from the testbed, across the walls (-x) [mm]"}


def plot_robustness(summaries: Mapping[tuple[str, float], GroupSummary], path: str | Path | None = None, *,
                    direction: str = "radial") -> Figure:
    """Two panels (constraint 1, constraint 2): success rate vs magnitude [mm], one curve per
    condition, 95% Wilson intervals as error bars (slightly offset so they do not overlap).
    Returns the Figure; writes it to `path` (PNG) when given."""
    plt = pyplot()
    conditions = list(dict.fromkeys(c for c, _ in summaries))
    magnitudes = sorted({m for _, m in summaries})
    step = (magnitudes[-1] - magnitudes[0]) / max(len(magnitudes) - 1, 1) * 1000.0 or 1.0
    figure, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for axis, name, title in zip(axes, ("constraint_1", "constraint_2"), ("constraint 1", "constraint 2")):
        for index, condition in enumerate(conditions):
            x = np.array(magnitudes) * 1000.0 + (index - (len(conditions) - 1) / 2) * 0.06 * step
            rates = [getattr(summaries[(condition, m)], name) for m in magnitudes]
            y = np.array([r.rate for r in rates])
            errors = np.array([[r.rate - r.low for r in rates], [r.high - r.rate for r in rates]])
            axis.errorbar(x, y, yerr=errors, marker="o", capsize=3, label=condition)
        axis.set_title(f"{title} (n = {rates[0].trials} per point, 95% Wilson)")
        axis.set_xlabel(ROBUSTNESS_X_LABELS.get(direction, "base positioning error [mm]"))
        axis.set_ylim(-0.05, 1.05)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("success rate")
    axes[1].legend()
    return _finish(plt, figure, path, dpi=120, tight=True)


def plot_sweep(names: Sequence[str], grids: Sequence[Sequence[float]],
               summaries: Mapping[tuple[float, ...], GroupSummary], path: str | Path | None = None,
               condition: str = "normal") -> Figure:
    """One parameter: success rates (95% Wilson) and mean time against the value. Two: heat maps of
    the success rate (both constraints) and of the mean time (rows: the first parameter).
    Returns the Figure; writes it to `path` (PNG) when given."""
    plt = pyplot()
    if len(names) == 1:
        values = grids[0]
        figure, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
        for name, label in (("constraint_1", "constraint 1"), ("constraint_2", "constraint 2"), ("success", "both")):
            rates = [getattr(summaries[(v,)], name) for v in values]
            y = np.array([r.rate for r in rates])
            errors = np.array([[r.rate - r.low for r in rates], [r.high - r.rate for r in rates]])
            left.errorbar(values, y, yerr=errors, marker="o", capsize=3, label=label)
        left.set_ylim(-0.05, 1.05)
        left.set_ylabel("success rate (95% Wilson)")
        left.legend()
        times = [summaries[(v,)] for v in values]
        right.errorbar(values, [s.time_mean_s for s in times],
                       yerr=[0.0 if np.isnan(s.time_std_s) else s.time_std_s for s in times], marker="o", capsize=3)
        right.set_ylabel("execution time [s] (mean ± std)")
        for axis in (left, right):
            axis.set_xlabel(f"{names[0]} (condition {condition})")
            axis.grid(alpha=0.3)
    else:
        rows, cols = grids[0], grids[1]
        success = np.array([[summaries[(r, c)].success.rate for c in cols] for r in rows])
        times = np.array([[summaries[(r, c)].time_mean_s for c in cols] for r in rows])
        figure, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        for axis, data, title, fmt, cmap in ((axes[0], success, "success rate (both constraints)", "{:.0%}", "viridis"),
                                             (axes[1], times, "mean execution time [s]", "{:.3g}", "magma")):
            image = axis.imshow(data, origin="lower", cmap=cmap, aspect="auto")
            figure.colorbar(image, ax=axis)
            axis.set_xticks(range(len(cols)), [f"{c:g}" for c in cols])
            axis.set_yticks(range(len(rows)), [f"{r:g}" for r in rows])
            axis.set_xlabel(names[1])
            axis.set_ylabel(names[0])
            axis.set_title(title)
            for i in range(len(rows)):
                for j in range(len(cols)):
                    bright = image.norm(data[i, j]) > 0.6  # dark text on the bright end of the map
                    axis.text(j, i, fmt.format(data[i, j]), ha="center", va="center",
                              color="k" if bright else "w", fontsize=8)
    return _finish(plt, figure, path, dpi=120, tight=True)


def plot_tolerance(report, path: str | Path | None = None) -> Figure:
    """One panel per direction of a `ToleranceReport`: per variant, the fraction of units whose
    tolerance is >= r against the grid error r [mm] (under monotonicity the success rate at r) with
    its 95% Wilson interval as a band. Returns the Figure; writes it to `path` (PNG) when given."""
    plt = pyplot()
    directions = list(report.directions)
    figure, axes = plt.subplots(1, len(directions), figsize=(5.5 * len(directions), 4.2), sharey=True, squeeze=False)
    grid_mm = np.array(report.grid) * 1000.0
    styles = ("-", "--", "-.", ":")
    for axis, direction in zip(axes[0], directions):
        for index, variant in enumerate(report.variants):
            curve = report.curve(variant, direction)
            if curve[0] is None:
                continue
            rate = np.array([c.rate for c in curve])
            # Equal curves (zero and normal often are) stay visible: their own line style each.
            line, = axis.plot(grid_mm, rate, styles[index % len(styles)], marker="o", markersize=3,
                              label=f"{variant.label} (n = {curve[0].trials})")
            axis.fill_between(grid_mm, [c.low for c in curve], [c.high for c in curve],
                              color=line.get_color(), alpha=0.08, linewidth=0)
        axis.set_title(f"{direction}: units with tolerance >= r (95% Wilson)")
        axis.set_xlabel(ROBUSTNESS_X_LABELS.get(direction, f"base positioning error ({direction}) [mm]"))
        axis.set_ylim(-0.05, 1.05)
        axis.grid(alpha=0.3)
    axes[0][0].set_ylabel("fraction inserting both constraints")
    if axes[0][-1].get_legend_handles_labels()[0]:  # no finished unit yet: no curve to name
        axes[0][-1].legend(fontsize=8)
    return _finish(plt, figure, path, dpi=120, tight=True)


def plot_generalize(report, path: str | Path | None = None) -> Figure:
    """One panel per property of a `GeneralizeReport`: per variant, the success rate (both
    constraints, 95% Wilson error bars) at each fixed point and at the demonstrated value, against
    the value (a factor of the demonstrated one on a log axis, or the absolute value); the
    bisection's median limits per side as dotted lines. Returns the Figure; writes it to `path`."""
    from .experiments.generalize_properties import PROPERTIES

    plt = pyplot()
    names = [name for name in PROPERTIES if any(row.field == name for row in report.rows)]
    figure, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.8), sharey=True, squeeze=False)
    variants = list(dict.fromkeys(row.variant for row in report.rows))
    for axis, name in zip(axes[0], names):
        prop = PROPERTIES[name]
        nominal = float(report.scene[name])
        scale = (lambda v: v / nominal) if prop.relative else (lambda v: v)
        for index, variant in enumerate(variants):
            points = sorted([(scale(row.value), row.rate) for row in report.rows
                             if (row.field, row.variant) == (name, variant)]
                            + ([(scale(nominal), report.nominal[variant])] if variant in report.nominal else []),
                            key=lambda point: point[0])
            shift = 0.02 * (index - (len(variants) - 1) / 2)  # side by side, so that the bars do not overlap
            x = np.array([p for p, _ in points])
            x = x * (1.0 + shift) if prop.log else x + shift * 0.25 * (prop.bounds(report.scene)[1] - prop.bounds(report.scene)[0])
            y = np.array([r.rate for _, r in points])
            errors = np.array([[r.rate - r.low for _, r in points], [r.high - r.rate for _, r in points]])
            axis.errorbar(x, y, yerr=errors, marker="o", capsize=3, label=variant)
        for side in ("low", "high"):
            limits = sorted(lim.last_success for lim in report.limits
                            if (lim.field, lim.side) == (name, side) and lim.last_success is not None)
            if limits:
                axis.axvline(scale(limits[len(limits) // 2]), linestyle=":", color="grey")
        axis.axvline(scale(nominal), color="black", linewidth=0.8)
        if prop.log:
            axis.set_xscale("log")
        axis.set_xlabel(f"{name} (x demonstrated)" if prop.relative else f"{name}{' [' + prop.unit + ']' if prop.unit else ''}")
        axis.set_ylim(-0.05, 1.05)
        axis.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (both constraints)")
    axes[0][-1].legend(fontsize=8)
    return _finish(plt, figure, path, dpi=120, tight=True)
