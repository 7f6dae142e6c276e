"""The figures of one demonstration or execution: paper Fig. 6 (`plot_plan`), Fig. 7
(`plot_fig7` over `read_primitive_log`) and a recording's grasp sequence (`plot_grasp_sequence`).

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
from typing import TYPE_CHECKING, Mapping

import numpy as np

from .._core import ParameterError
from .backend import finish, pyplot

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["STATE_LEVELS", "plot_plan", "read_primitive_log", "plot_fig7", "plot_grasp_sequence"]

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
    return finish(plt, fig, path, dpi=100)


_SIGNALS = ("time", "pose_d", "pose", "wrench_d", "wrench")
_LOG = ("time", "tau", "e", "e_norm", "m", "d", "k")
#: The energy account's columns (docs/control.md), in records made since the account exists.
_ENERGY = ("storage", "power_port", "power_reference", "power_dissipated", "power_gain", "power_numerical", "tank")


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
    from ..recording.demonstration import Demonstration
    from ..plan import extract_plan
    from ..execution.task_plan import to_task_plan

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
        axes[0, column].set_title(f"{condition}: {_ordinal(index)} haptic primitive ({data['arm']} arm)")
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
    return finish(plt, figure, path, dpi=110, tight=True)


def _ordinal(index: int) -> str:
    return ("first", "second", "third")[index] if index < 3 else f"#{index + 1}"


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
    return finish(plt, figure, path, dpi=100)


#: The x axis of the robustness figure per error direction (`Perturbation.from_seed`).
