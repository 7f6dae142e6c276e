"""`dlomimic inspect` / `dlomimic.inspect_recording`: the summary of a demonstration and of an
execution recording against what the streams say when read directly with h5py and NumPy, the
virtual operator's own event log, and the execution's result."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic.strict_json import json_text

from figure_data import assert_written, spy_on_figures

TESTS = Path(__file__).resolve().parent


def dlomimic_command(*args):
    return subprocess.run([sys.executable, "-m", "dlomimic", *map(str, args)], capture_output=True, text=True,
                          timeout=120, env=dict(os.environ, PYTHONPATH=str(TESTS)))


def streams_expectation(path):
    """Events, peaks and flags straight from the HDF5 datasets (no dlomimic reader)."""
    with h5py.File(path, "r") as f:
        t = f["t"][:]
        events, peaks = [], {}
        for arm in ("left", "right"):
            grasp_point = f[f"{arm}/grasp_point"][:]
            change = np.flatnonzero(np.diff((grasp_point != 0).astype(int))) + 1  # first sample after a change
            held = grasp_point[0] != 0
            if held:
                events.append((t[0], arm, "grasp"))
            for k in change:
                held = not held
                events.append((t[k], arm, "grasp" if held else "release"))
            force = np.sqrt((f[f"{arm}/wrench"][:, :3] ** 2).sum(axis=1))
            peaks[arm] = (force.max(), t[force.argmax()])
        flags = tuple(bool(f["sim"].attrs[n]) if "sim" in f and n in f["sim"].attrs else None
                      for n in ("constraint_1", "constraint_2"))
    return t, sorted(events), peaks, flags


def check_against_streams(summary, path):
    t, events, peaks, flags = streams_expectation(path)
    assert summary.samples == len(t) and summary.duration == pytest.approx(t[-1] - t[0])
    assert sorted((e.t, e.arm, e.kind) for e in summary.events) == events
    for arm, (peak, when) in peaks.items():
        assert summary.arms[arm].peak_force == pytest.approx(peak) and summary.arms[arm].peak_force_t == when
    assert (summary.constraint_1, summary.constraint_2) == flags


def check_sequence_figure(figure, path, png) -> None:
    """The grasping-sequence figure of the recording `path`, against its streams read with h5py:
    one bar per holding run (grasp point != 0) on the arm's row (left 1, right 0), and |f| of
    each arm over time with its peak marked."""
    assert_written(figure, png, dpi=100)
    gantt, forces = figure.axes
    with h5py.File(path, "r") as f:
        t = f["t"][:]
        bars = iter(gantt.collections)
        for arm, row in (("left", 1), ("right", 0)):
            held = np.concatenate([[0], (f[f"{arm}/grasp_point"][:] != 0).astype(int), [0]])
            edges = np.flatnonzero(np.diff(held))
            for start, stop in zip(edges[0::2], edges[1::2]):
                (box,) = next(bars).get_paths()
                expected = (t[start], t[stop] if stop < len(t) else t[-1])
                np.testing.assert_allclose((box.vertices[:, 0].min(), box.vertices[:, 0].max()), expected, atol=1e-9)
                assert box.vertices[:, 1].min() < row < box.vertices[:, 1].max()
            force = np.sqrt((f[f"{arm}/wrench"][:, :3] ** 2).sum(axis=1))
            curve, peak = (line for line in forces.get_lines() if line.get_label().startswith(f"{arm} "))
            np.testing.assert_array_equal(curve.get_xdata(), t)
            np.testing.assert_allclose(curve.get_ydata(), force, rtol=1e-12)
            assert (peak.get_xdata()[0], peak.get_ydata()[0]) == pytest.approx((t[force.argmax()], force.max()))
        assert next(bars, None) is None  # no other bar
    assert forces.get_ylabel() == "|f| [N]" and forces.get_xlabel() == "t [s]"


def test_a_demonstration(demo_recording, demo_path, tmp_path, monkeypatch):
    png = tmp_path / "sequence.png"
    drawn = spy_on_figures(monkeypatch)
    summary = dlomimic.inspect_recording(demo_path, plot=png)
    assert summary.kind == "demonstration" and summary.outcome == {}
    check_against_streams(summary, demo_path)
    # The virtual operator's own log, noted while it acted (its times lag the fingers' contact):
    # the same grasps and releases in the same order, on the same arc lengths.
    logged = sorted(demo_recording.events, key=lambda e: e.t)
    assert [(e.arm, e.kind) for e in summary.events] == [(e.arm, e.kind) for e in logged]
    assert np.allclose([e.arc_length for e in summary.events], [e.arc_length for e in logged], atol=0.005)
    assert np.all(np.abs(np.array([e.t for e in summary.events]) - [e.t for e in logged]) < 1.5)
    assert [summary.constraint_1, summary.constraint_2] == list(demo_recording.constraints)
    (figure,) = drawn["plot_grasp_sequence"]
    check_sequence_figure(figure, demo_path, png)
    assert len(figure.axes[0].collections) == sum(e.kind == "grasp" for e in logged)  # a bar per grasp made
    text = str(summary)
    assert text.splitlines()[0] == f"demonstration: {demo_path}"
    assert f"duration      {summary.duration:.3f} s ({summary.samples} samples at 1000 Hz)" in text
    assert text.count(" grasp   at arc length ") == sum(e.kind == "grasp" for e in logged)


def test_an_execution_recording_and_the_command(tmp_path, capsys, monkeypatch):
    from dlomimic import cli

    from test_execution import ARC, grasp_and_lift_plan

    plan, _ = grasp_and_lift_plan()
    path = tmp_path / "execution.h5"
    result = dlomimic.execute(plan, "normal", seed=3, run=dlomimic.RunOptions(record=path, perception="oracle"))
    summary = dlomimic.inspect_recording(path)
    assert summary.kind == "execution"
    check_against_streams(summary, path)
    assert summary.outcome == {"condition": "normal", "seed": 3, "reason": result.reason.name, "message": result.message}
    assert (summary.constraint_1, summary.constraint_2) == (result.constraint_1, result.constraint_2)
    # The one grasp of the plan, by the left arm at the marker, after the look that asked for it.
    grasps = [e for e in summary.events if e.kind == "grasp"]
    assert [e.arm for e in grasps] == ["left"] and abs(grasps[0].arc_length - ARC) < 0.02
    assert grasps[0].t > result.grasps[0]["time"]
    assert summary.arms["right"].grasps == []

    png = tmp_path / "out.png"
    drawn = spy_on_figures(monkeypatch)
    assert cli.main(["inspect", str(path), "--json", "--plot", str(png)]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json_text(summary.to_dict()))
    check_sequence_figure(*drawn["plot_grasp_sequence"], path, png)
    text = dlomimic_command("inspect", path)
    assert text.returncode == 0 and text.stdout == str(summary) + "\n"


def test_bad_recordings_are_one_line_errors(tmp_path):
    missing = tmp_path / "missing.h5"
    process = dlomimic_command("inspect", missing)
    assert process.returncode == 2 and process.stderr == f"dlomimic inspect: {missing}: no such file\n"
    text = tmp_path / "notes.h5"
    text.write_text("not HDF5")
    process = dlomimic_command("inspect", text)
    assert process.returncode == 2 and len(process.stderr.splitlines()) == 1
    assert process.stderr.startswith(f"dlomimic inspect: {text}")
    with pytest.raises(dlomimic.recording.DemonstrationError, match="no such file"):
        dlomimic.inspect_recording(missing)


def test_holding_runs_of_a_hand_made_stream():
    from dlomimic.recording.inspection import holding_runs

    t = np.arange(10) * 0.5
    grasp_point = np.array([0.3, 0.3, 0.0, 0.0, 0.7, 0.71, 0.69, 0.0, 0.5, 0.5])
    assert holding_runs(t, grasp_point) == [(0.0, 1.0, 0.3), (2.0, 3.5, 0.7), (4.0, None, 0.5)]
    assert holding_runs(t, np.zeros(10)) == []
