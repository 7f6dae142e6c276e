"""Every figure of dlomimic.figures checked by its data: the Figure each function returns holds the
source arrays as its series (Line2D x and y, bar heights, error bars), the expected number of
series and the axis labels; the PNG it writes is that figure (its pixel size)."""
from __future__ import annotations

import matplotlib
import numpy as np
import scipy.stats

matplotlib.use("Agg")

import dlomimic  # noqa: E402
from dlomimic import figures  # noqa: E402
from dlomimic.experiments.stats import summarize  # noqa: E402

from figure_data import assert_written, errorbars_of, labels_of, lines_of  # noqa: E402


def wilson(successes: int, trials: int) -> tuple[float, float]:
    interval = scipy.stats.binomtest(successes, trials).proportion_ci(confidence_level=0.95, method="wilson")
    return interval.low, interval.high


def outcomes(c1: list[bool], c2: list[bool], times=None) -> list[dict]:
    """Trial results in execute's contract with the given constraint flags (seeds 0, 1, ...)."""
    times = times if times is not None else [10.0 + i for i in range(len(c1))]
    return [{"constraint_1": a, "constraint_2": b, "time_s": t, "peak_force_n": 5.0, "seed": i, "status": "finished"}
            for i, (a, b, t) in enumerate(zip(c1, c2, times))]


# --- Fig. 6 ---------------------------------------------------------------------------------------

def test_fig6_plots_each_arms_grasp_point_and_its_extracted_states(tmp_path):
    from synthetic_demo import synthetic_demonstration

    demo = synthetic_demonstration()
    segments = dlomimic.extract_plan(demo).segments
    png = tmp_path / "fig6.png"
    figure = figures.plot_plan(demo, segments, png)
    assert_written(figure, png, dpi=100)
    top, bottom = figure.axes
    assert labels_of(top) == ["left", "right"] and labels_of(bottom) == ["left", "right"]
    (t_left, y_left), (t_right, y_right) = lines_of(top)
    np.testing.assert_array_equal(t_left, demo.t)
    np.testing.assert_array_equal(t_right, demo.t)
    np.testing.assert_array_equal(y_left, demo.left.grasp_point)
    np.testing.assert_array_equal(y_right, demo.right.grasp_point)
    # Paper Fig. 6: left solid, right dashed; the states bottom-up I, G, S, M, held until the next.
    assert [line.get_linestyle() for line in top.get_lines()] == ["-", "--"]
    assert [line.get_linestyle() for line in bottom.get_lines()] == ["-", "--"]
    assert {line.get_drawstyle() for line in bottom.get_lines()} == {"steps-post"}
    level = {"I": 0, "G": 1, "S": 2, "M": 3}
    edges = [s.start for s in segments] + [segments[-1].end]
    for (x, y), arm in zip(lines_of(bottom), ("left", "right")):
        states = [getattr(s, arm) for s in segments]
        np.testing.assert_array_equal(x, edges)
        np.testing.assert_array_equal(y, [level[s] for s in states + states[-1:]])
    assert [tick.get_text() for tick in bottom.get_yticklabels()] == ["I", "G", "S", "M"]
    assert top.get_ylabel() == "grasp point y [m]" and bottom.get_xlabel() == "t [s]"
    assert bottom.get_ylabel() == "state"
    assert bottom.get_xlim() == (demo.t[0], demo.t[-1])
    # The synthetic demonstration's sequence: the left arm grasps first, at 0.3 m; the right at 0.7 m.
    assert [getattr(segments[1], arm) for arm in ("left", "right")] == ["G", "I"]
    assert set(np.unique(y_left)) == {0.0, 0.3} and set(np.unique(y_right)) == {0.0, 0.7}
    again = figures.plot_plan(demo, segments)  # without a path: the same figure, no file
    np.testing.assert_array_equal(again.axes[0].get_lines()[1].get_ydata(), demo.right.grasp_point)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig6.png"]


# --- benchmark ------------------------------------------------------------------------------------

def test_benchmark_bars_are_the_rates_per_worker_count(tmp_path):
    rates = {2: 150.0, 1: 90.0, 4: 240.0}
    png = tmp_path / "benchmark.png"
    figure = figures.plot_benchmark(rates, png, "double, 6 trials")
    assert_written(figure, png, dpi=110)
    (axis,) = figure.axes
    (bars,) = axis.containers
    assert [b.get_height() for b in bars] == [90.0, 150.0, 240.0]  # sorted by the worker count
    assert [tick.get_text() for tick in axis.get_xticklabels()] == ["1", "2", "4"]
    # Each bar's note: the rate and the speed-up over the smallest worker count.
    assert [text.get_text() for text in axis.texts] == ["90/h (x1.00)", "150/h (x1.67)", "240/h (x2.67)"]
    assert axis.get_xlabel() == "local worker processes" and axis.get_ylabel() == "trials per hour"
    assert axis.get_title() == "double, 6 trials"


# --- robustness and sweeps ------------------------------------------------------------------------

def test_robustness_curves_are_the_rates_with_their_wilson_intervals(tmp_path):
    magnitudes = [0.0, 0.01, 0.02]
    flags = {  # (condition, magnitude) -> (constraint 1 outcomes, constraint 2 outcomes) of 5 trials
        ("normal", 0.0): ([True] * 5, [True] * 4 + [False]),
        ("normal", 0.01): ([True] * 4 + [False], [True] * 2 + [False] * 3),
        ("normal", 0.02): ([True] * 3 + [False] * 2, [False] * 5),
        ("replay", 0.0): ([True] * 5, [True] * 5),
        ("replay", 0.01): ([True] + [False] * 4, [True] + [False] * 4),
        ("replay", 0.02): ([False] * 5, [False] * 5),
    }
    summaries = {key: summarize(key[0], outcomes(*value)) for key, value in flags.items()}
    png = tmp_path / "robustness.png"
    figure = figures.plot_robustness(summaries, png, direction="x")
    assert_written(figure, png, dpi=120)
    axes = figure.axes
    assert len(axes) == 2
    for index, axis in enumerate(axes):  # constraint 1, constraint 2
        bars = errorbars_of(axis)
        assert [label for label, *_ in bars] == ["normal", "replay"]
        xs = []
        for label, x, y, low, high in bars:
            successes = [sum(flags[(label, m)][index]) for m in magnitudes]
            np.testing.assert_allclose(y, [s / 5 for s in successes], rtol=0, atol=1e-15)
            intervals = np.array([wilson(s, 5) for s in successes])
            np.testing.assert_allclose(low, intervals[:, 0], atol=1e-12)
            np.testing.assert_allclose(high, intervals[:, 1], atol=1e-12)
            xs.append(x)
        # The two curves sit symmetrically about the magnitudes [mm], apart so that they do not overlap.
        np.testing.assert_allclose(np.mean(xs, axis=0), [0.0, 10.0, 20.0], atol=1e-12)
        assert np.all(xs[0] < xs[1]) and np.all(np.abs(xs[1] - xs[0]) < 2.0)
        assert axis.get_xlabel() == "base position error across the constraint walls (x) [mm]"
        assert axis.get_title() == f"constraint {index + 1} (n = 5 per point, 95% Wilson)"
    assert axes[0].get_ylabel() == "success rate"
    assert [text.get_text() for text in axes[1].get_legend().get_texts()] == ["normal", "replay"]


def test_a_one_parameter_sweep_plots_rates_and_times_against_the_value(tmp_path):
    values = [5.0, 10.0, 20.0]
    flags = {5.0: ([True] * 3, [False] * 3), 10.0: ([True] * 3, [True, True, False]), 20.0: ([False] * 3, [False] * 3)}
    times = {5.0: [10.0, 12.0, 14.0], 10.0: [20.0, 20.0, 23.0], 20.0: [30.0, 31.0, 35.0]}
    summaries = {(v,): summarize(f"p_tau={v:g}", outcomes(*flags[v], times=times[v])) for v in values}
    png = tmp_path / "sweep.png"
    figure = figures.plot_sweep(["p_tau"], [values], summaries, png, "high")
    assert_written(figure, png, dpi=120)
    rates, durations = figure.axes
    bars = errorbars_of(rates)
    assert [label for label, *_ in bars] == ["constraint 1", "constraint 2", "both"]
    for (label, x, y, low, high), index in zip(bars, (0, 1, None)):
        won = [sum(flags[v][index]) if index is not None else sum(a and b for a, b in zip(*flags[v])) for v in values]
        np.testing.assert_array_equal(x, values)
        np.testing.assert_allclose(y, [w / 3 for w in won], atol=1e-15)
        np.testing.assert_allclose(np.column_stack([low, high]), [wilson(w, 3) for w in won], atol=1e-12)
    (_, x, y, low, high), = errorbars_of(durations)
    np.testing.assert_array_equal(x, values)
    np.testing.assert_allclose(y, [np.mean(times[v]) for v in values], atol=1e-12)
    np.testing.assert_allclose(high - y, [np.std(times[v], ddof=1) for v in values], atol=1e-12)
    for axis in (rates, durations):
        assert axis.get_xlabel() == "p_tau (condition high)"
    assert rates.get_ylabel() == "success rate (95% Wilson)"
    assert durations.get_ylabel() == "execution time [s] (mean ± std)"


def test_a_two_parameter_sweep_draws_heat_maps_of_the_grid(tmp_path):
    rows, cols = [0.0, 1000.0], [10.0, 20.0, 40.0]
    rng = np.random.default_rng(3)
    flags = {(r, c): (list(rng.uniform(size=4) < 0.7), list(rng.uniform(size=4) < 0.5)) for r in rows for c in cols}
    times = {key: list(rng.uniform(20.0, 40.0, size=4)) for key in flags}
    summaries = {key: summarize(str(key), outcomes(*flags[key], times=times[key])) for key in flags}
    figure = figures.plot_sweep(["p_k", "p_tau"], [rows, cols], summaries, tmp_path / "sweep.png")
    success_axis, time_axis = figure.axes[:2]  # then the two colour bars
    assert len(figure.axes) == 4
    success = [[sum(a and b for a, b in zip(*flags[(r, c)])) / 4 for c in cols] for r in rows]
    mean_time = [[np.mean(times[(r, c)]) for c in cols] for r in rows]
    np.testing.assert_allclose(success_axis.get_images()[0].get_array(), success, atol=1e-15)
    np.testing.assert_allclose(time_axis.get_images()[0].get_array(), mean_time, atol=1e-12)
    for axis in (success_axis, time_axis):
        assert axis.get_xlabel() == "p_tau" and axis.get_ylabel() == "p_k"
        assert [t.get_text() for t in axis.get_xticklabels()] == ["10", "20", "40"]
        assert [t.get_text() for t in axis.get_yticklabels()] == ["0", "1000"]
    # Each cell is labelled with its value, row-major from the first parameter's first value.
    assert [t.get_text() for t in success_axis.texts] == [f"{v:.0%}" for row in success for v in row]
    assert [t.get_text() for t in time_axis.texts] == [f"{v:.3g}" for row in mean_time for v in row]


# --- the grasping sequence of a recording (dlomimic inspect --plot) -------------------------------

def test_the_grasp_sequence_shows_the_holding_runs_and_the_force_of_each_arm(tmp_path):
    n, dt = 3000, 0.001
    t = np.arange(n) * dt
    grasp = {"left": np.where((t >= 0.5) & (t < 1.5), 0.3, 0.0), "right": np.where(t >= 2.0, 0.72, 0.0)}
    wrench = {arm: np.zeros((n, 6)) for arm in grasp}
    wrench["left"][:, 0] = 3.0 * np.sin(2 * np.pi * t)
    wrench["right"][:, 1], wrench["right"][:, 2] = 4.0 * t, -3.0 * t  # |f| = 5 t, peak at the end
    pose = np.tile([0.5, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], (n, 1))
    base = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (n, 1))
    arm = lambda name: {"pose": pose, "wrench": wrench[name], "gripper": np.full(n, 0.04),  # noqa: E731
                        "gripper_command": np.zeros(n), "grasp_point": grasp[name], "joint_positions": np.zeros((n, 7))}
    path = tmp_path / "recording.h5"
    dlomimic.Demonstration.from_arrays(t, arm("left"), arm("right"), base, base, {}, rate_hz=1000.0).save(path)
    summary = dlomimic.inspect_recording(path)
    force = {name: np.linalg.norm(wrench[name][:, :3], axis=1) for name in grasp}
    png = tmp_path / "sequence.png"
    figure = figures.plot_grasp_sequence(summary, t, force, png)
    assert_written(figure, png, dpi=100)
    gantt, forces = figure.axes
    # One bar per holding run: left [0.5, 1.5) on row 1, right from 2.0 s to the end on row 0.
    runs = [(path_.vertices[:, 0].min(), path_.vertices[:, 0].max(), np.ptp(path_.vertices[:, 1]) / 2
             + path_.vertices[:, 1].min())
            for bars in gantt.collections for path_ in bars.get_paths()]
    np.testing.assert_allclose(runs, [(0.5, 1.5, 1.0), (2.0, t[-1], 0.0)], atol=1e-9)
    assert [text.get_text() for text in gantt.texts] == ["s = 0.300 m", "s = 0.720 m"]
    rows = {tick.get_text(): position for tick, position in zip(gantt.get_yticklabels(), gantt.get_yticks())}
    assert rows == {"left": 1.0, "right": 0.0}
    series = lines_of(forces)
    assert labels_of(forces) == ["left |f|", f"left peak {3.0:.1f} N", "right |f|", f"right peak {5 * t[-1]:.1f} N"]
    np.testing.assert_array_equal(series[0][0], t)
    np.testing.assert_allclose(series[0][1], np.abs(3.0 * np.sin(2 * np.pi * t)), atol=1e-12)
    np.testing.assert_allclose(series[2][1], 5.0 * t, atol=1e-12)
    left_peak = int(np.argmax(np.abs(np.sin(2 * np.pi * t))))
    np.testing.assert_allclose(series[1], [[t[left_peak]], [3.0]], atol=1e-12)
    np.testing.assert_allclose(series[3], [[t[-1]], [5.0 * t[-1]]], atol=1e-12)
    assert forces.get_ylabel() == "|f| [N]" and forces.get_xlabel() == "t [s]"
    assert gantt.get_title() == "grasping sequence: recording.h5 (demonstration)"
