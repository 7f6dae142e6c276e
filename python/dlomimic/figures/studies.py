"""The figures of the studies: throughput against workers (`plot_benchmark`), the robustness study
and the parameter sweeps (`plot_robustness`, `plot_sweep`, over `dlomimic.experiments.stats`'
GroupSummary values), the tolerance study's curves (`plot_tolerance`) and the generalization study
(`plot_generalize`), one panel per property."""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .backend import finish, pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..experiments.stats import GroupSummary

__all__ = ["ROBUSTNESS_X_LABELS", "plot_benchmark", "plot_robustness", "plot_sweep", "plot_tolerance",
           "plot_generalize"]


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
    return finish(plt, figure, path, dpi=110, tight=True)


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
    return finish(plt, figure, path, dpi=120, tight=True)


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
    return finish(plt, figure, path, dpi=120, tight=True)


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
    return finish(plt, figure, path, dpi=120, tight=True)


def plot_generalize(report, path: str | Path | None = None) -> Figure:
    """One panel per property of a `GeneralizeReport`: per variant, the success rate (both
    constraints, 95% Wilson error bars) at each fixed point and at the demonstrated value, against
    the value (a factor of the demonstrated one on a log axis, or the absolute value); the
    bisection's median limits per side as dotted lines. Returns the Figure; writes it to `path`."""
    from ..experiments.generalize_properties import PROPERTIES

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
    return finish(plt, figure, path, dpi=120, tight=True)
