"""The public command paths checked by what they produce, not by their exit status alone:
`dlomimic execute` (JSON and text, the error-model flags, --carry, --passivity, --record), `dlomimic
run` (the main job, against the committed Table II trial line), `experiment fig7` and `experiment
benchmark`, `demo record` to completion, `replay` of a moving demonstration and every `bench`
subcommand. Executions are cut short with --timeout where the check needs only their start; the
session's demonstration (conftest.demo_path) is reused."""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic import cli
from dlomimic.recording.execution import read_execution
from dlomimic.strict_json import json_safe

from conftest import REPO_ROOT
from figure_data import assert_written, cell, spy_on_figures

TESTS = Path(__file__).resolve().parent
COMMITTED = REPO_ROOT / "docs" / "results" / "table2_tube" / "trials.jsonl"
#: Robot time of the short executions [s]: the plan's first hand-over and the start of its first
#: Manipulate (state 3, I_l M_r, from about 22 s on the session's demonstration) fit in it.
SHORT = 30.0


def dlomimic_command(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "dlomimic", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, PYTHONPATH=str(TESTS)))


def in_process(argv: list[str]) -> str:
    """stdout of `dlomimic ARGV` run in this process (so that its figures can be spied on)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert cli.main(argv) == 0
    return out.getvalue()


def strict(value):
    """`value` as the command's strict JSON renders it (NaN -> null, tuples -> lists)."""
    return json.loads(json.dumps(json_safe(value)))


# --- dlomimic execute ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def unperturbed(demo_path, tmp_path_factory):
    """`execute --json --no-perturbation --passivity tank --record`, cut at SHORT s."""
    record = tmp_path_factory.mktemp("execute") / "unperturbed.h5"
    process = dlomimic_command("execute", demo_path, "--json", "--no-perturbation", "--passivity", "tank",
                               "--record", record, "--timeout", SHORT, "--perception", "oracle")
    assert process.returncode == 0, process.stderr
    return json.loads(process.stdout), record


@pytest.fixture(scope="module")
def perturbed(demo_path, tmp_path_factory):
    """`execute` (text output) with seed 4, --base-error 0.03 --error-direction x- --carry absolute
    --record, cut at SHORT s."""
    record = tmp_path_factory.mktemp("execute") / "perturbed.h5"
    process = dlomimic_command("execute", demo_path, "--seed", 4, "--base-error", 0.03, "--error-direction", "x-",
                               "--carry", "absolute", "--record", record, "--timeout", SHORT, "--perception", "oracle")
    assert process.returncode == 0, process.stderr
    return process.stdout, record


def check_recording(record: Path, result: dict, demo_path: Path) -> dlomimic.Demonstration:
    """The recording loads as a demonstration, spans the execution's robot time, and stores the
    result the command reported."""
    recording = dlomimic.Demonstration.load(record)
    assert recording.n_samples == round(result["time_s"] * 1000.0)  # one sample per 1 ms cycle
    assert recording.t[-1] == pytest.approx(result["time_s"], abs=1e-9)
    assert recording.duration == pytest.approx(result["time_s"] - 0.001, abs=1e-9)
    stored = read_execution(record)
    assert {k: v for k, v in strict(stored["result"]).items() if k in result} == strict(result)
    assert stored["step"].shape == (recording.n_samples,)
    assert json.loads(recording.scene_json) == json.loads(dlomimic.Demonstration.load(demo_path).scene_json)
    return recording


def test_execute_json_without_perturbation(unperturbed, demo_path):
    result, record = unperturbed
    assert result["condition"] == "normal" and result["seed"] == 0
    # --no-perturbation: no base offset, no tracking error, no depth noise.
    assert result["perturbation"] == {"seed": 0, "dx": 0.0, "dy": 0.0, "dyaw": 0.0, "tracking_error": 0.0,
                                      "depth_noise": 0.0}
    # --timeout: the robot time stops there; the plan got as far as its first Manipulate.
    assert result["reason"] == "timeout" and result["time_s"] == pytest.approx(SHORT, abs=1e-6)
    assert 4 <= result["states_reached"] < result["states_total"] == 10
    assert "grasps" not in result  # the JSON leaves them out (docs/execution.md)
    recording = check_recording(record, result, demo_path)
    # The simulated base stood where the demonstration's did.
    np.testing.assert_array_equal(recording.base_pose, np.broadcast_to(
        dlomimic.Demonstration.load(demo_path).base_pose[0], recording.base_pose.shape))


def test_execute_passivity_tank_runs_the_energy_tank(unperturbed):
    """--passivity tank: the first haptic primitive's tank level is a number inside [tank_min,
    tank_max] (AdmittanceParams' defaults 0.01, 1.0 J) and starts at tank_initial (0.5 J); without
    the flag it is NaN (no tank), as in the perturbed run."""
    _, record = unperturbed
    with h5py.File(record, "r") as f:
        tank = f["primitives/0000/tank"][:]
        storage = f["primitives/0000/storage"][:]
    assert tank.size > 1000 and np.all(np.isfinite(tank))
    assert tank[0] == pytest.approx(0.5, abs=0.01)
    assert np.all((tank >= 0.01 - 1e-12) & (tank <= 1.0 + 1e-12))
    assert np.all(np.isfinite(storage)) and np.all(storage >= -1e-12)


def test_execute_text_reports_the_flags_perturbation(perturbed, demo_path):
    stdout, record = perturbed
    stored = read_execution(record)["result"]
    # --base-error 0.03 --error-direction x-: dx = -r exactly, dy = 0; dyaw is seed 4's draw,
    # after the two box draws of the same stream (dlomimic.execution.perturbation).
    rng = np.random.default_rng(4)
    rng.uniform(-0.03, 0.03, size=2)
    dyaw = rng.uniform(-0.001, 0.001)
    assert stored["perturbation"] == pytest.approx({"seed": 4, "dx": -0.03, "dy": 0.0, "dyaw": dyaw,
                                                    "tracking_error": 0.005, "depth_noise": 0.002}, abs=1e-15)
    lines = stdout.splitlines()
    assert lines[0] == f"condition normal, seed 4: perturbation dx = -30.00 mm, dy = +0.00 mm, dyaw = {dyaw * 1000:+.3f} mrad"
    assert lines[1] == "constraint_1: False  (never held the tube)" and lines[2].startswith("constraint_2: False")
    assert re.fullmatch(rf"time_s: {SHORT:.1f}  \(wall [\d.]+ s, stop: timeout: .+\)", lines[3]), lines[3]
    assert lines[4].startswith("peak |f| [N] G / S / M / I: left ")
    recording = check_recording(record, {k: stored[k] for k in ("time_s", "reason", "perturbation")}, demo_path)
    # The simulated base moved by the drawn error: x by dx, yaw by dyaw.
    demo_base = dlomimic.Demonstration.load(demo_path).base_pose[0]
    np.testing.assert_allclose(recording.base_pose[0, :3], demo_base[:3] + [-0.03, 0.0, 0.0], atol=1e-12)
    assert 2 * math.atan2(recording.base_pose[0, 6], recording.base_pose[0, 3]) == pytest.approx(dyaw, abs=1e-12)
    with h5py.File(record, "r") as f:  # passivity off: no tank
        assert np.all(np.isnan(f["primitives/0000/tank"][:]))


def test_execute_carry_absolute_goes_to_the_demonstrated_end_pose(perturbed, demo_path):
    """--carry absolute: the right arm's hand-over carry (state 2, S_l G_r) ends at the demonstrated
    carry_to position in the base frame, not at the located grasp plus the demonstrated displacement
    (the relative carry), which the base error moves by about 30 mm."""
    from dlomimic.execution.task_plan import to_task_plan

    _, record = perturbed
    demo = dlomimic.Demonstration.load(demo_path)
    task = to_task_plan(dlomimic.extract_plan(demo))
    grasp = task.steps[2].right
    assert grasp.kind == "G" and grasp.carry_to is not None
    stored = read_execution(record)
    recording = dlomimic.Demonstration.load(record)
    end = np.flatnonzero(stored["step"] == 2)[-1]  # the last sample of state 2
    reached = recording.right.pose[end, :3]
    located = next(g for g in stored["result"]["grasps"] if g["arm"] == "right")["position"]
    relative = np.asarray(located) + (grasp.carry_to[:3] - grasp.grasp_pose[:3])
    assert np.linalg.norm(reached - grasp.carry_to[:3]) < 0.003, reached - grasp.carry_to[:3]
    assert np.linalg.norm(reached - relative) > 0.02
    # The left arm's moving Support of the same state goes to its demonstrated end position too.
    np.testing.assert_allclose(recording.left.pose[end, :3], task.steps[2].left.motion_end[:3], atol=0.003)


# --- dlomimic run: the main job -----------------------------------------------------------------

@pytest.fixture(scope="module")
def main_job_run(demo_path, tmp_path_factory):
    """`dlomimic run --demo DEMO --conditions high --workers 1` (in this process, figures spied on).
    High, seed 0: the Table II row and seed no other test executes (zero's seed 0 runs in
    test_main_job, normal's in test_experiments_execution)."""
    out = tmp_path_factory.mktemp("run") / "out"
    with pytest.MonkeyPatch.context() as monkeypatch:
        drawn = spy_on_figures(monkeypatch)
        stdout = in_process(["run", "--demo", str(demo_path), "--conditions", "high", "--workers", "1",
                             "--out", str(out)])
    return out, stdout, drawn


def test_run_executes_the_committed_table2_trial(main_job_run, demo_path):
    """The main job's high execution of seed 0 is Table II's committed trial line for the same
    demonstration content, condition and seed (computed by another process, in another session)."""
    from dlomimic.experiments import TrialCache
    from dlomimic.experiments.trials import paired_specs

    out, stdout, drawn = main_job_run
    committed = TrialCache(COMMITTED).records.get(paired_specs(demo_path, ["high"], 1)[0].key)
    assert committed is not None, "docs/results/table2_tube/trials.jsonl holds no line of this demonstration"
    expected = committed["result"]
    summary = json.loads((out / "table2.json").read_text())
    (result,) = summary["results"]
    for field in ("constraint_1", "constraint_2", "time_s", "peak_force", "reason", "states_reached", "perturbation"):
        assert result[field] == expected[field], field
    # The printed Table II row and the state sequence are the same figures.
    row = next(line for line in stdout.splitlines() if line.startswith("high "))
    flags = ["success" if expected[f"constraint_{i}"] else "fail" for i in (1, 2)]
    assert row.split() == ["high", f"{expected['time_s']:.1f}", "s", *flags, expected["reason"]]
    plan = dlomimic.extract_plan(dlomimic.Demonstration.load(demo_path))
    assert f"extracted state sequence: S = ({', '.join(plan.states())})" in stdout
    assert summary["segments"] == [{"start": s.start, "end": s.end, "left": s.left, "right": s.right}
                                   for s in plan.segments]
    # The recording spans the execution; Fig. 6 is the demonstration's grasp sequence.
    recording = dlomimic.Demonstration.load(out / "execution_high.h5")
    assert recording.t[-1] == pytest.approx(expected["time_s"], abs=1e-9)
    (fig6,) = drawn["plot_plan"]
    assert_written(fig6, out / "fig6.png", dpi=100)
    np.testing.assert_array_equal(fig6.axes[0].get_lines()[1].get_ydata(),
                                  dlomimic.Demonstration.load(demo_path).right.grasp_point)
    assert sorted(p.name for p in out.iterdir()) == ["execution_high.h5", "fig6.png", "table2.json"]


def test_experiment_fig7_plots_the_recorded_first_primitive(main_job_run, demo_path, tmp_path, monkeypatch):
    """`experiment fig7 --conditions high --energy` on the main job's recording of the same
    execution (high, seed 0; fig7 executes only what is not recorded yet): the figure's column
    are the recording's first haptic primitive, its desired pose rebuilt from the plan."""
    from dlomimic.figures import read_primitive_log

    out, _, _ = main_job_run
    fig7 = tmp_path / "fig7"
    fig7.mkdir()
    shutil.copy(out / "execution_high.h5", fig7 / "execution_high_seed0.h5")
    drawn = spy_on_figures(monkeypatch)
    stdout = in_process(["experiment", "fig7", "--demo", str(demo_path), "--conditions", "high", "--energy",
                         "--out", str(fig7)])
    assert stdout.splitlines() == [f"wrote {fig7 / 'fig7.png'}"]  # no execution ran
    (figure,) = drawn["plot_fig7"]
    assert_written(figure, fig7 / "fig7.png", dpi=110)
    assert len(figure.axes) == 7 + 2  # seven rows, the twin axes of m and of the dissipated power
    with h5py.File(out / "execution_high.h5", "r") as f:
        arm = f["primitives/0000"].attrs["arm"]
        log = {name: f[f"primitives/0000/{name}"][:] for name in ("time", "d", "k", "m", "storage", "power_gain")}
        t, pose = f["t"][:], f[f"{arm}/pose"][:]
    data = read_primitive_log(out / "execution_high.h5", 0, demo_path)
    elapsed = log["time"] - log["time"][0]
    desired, actual = cell(figure, 0, 0)[0].get_lines()  # (a) y
    np.testing.assert_array_equal(desired.get_xdata(), elapsed)
    np.testing.assert_array_equal(desired.get_ydata(), data["pose_d"][:, 1])
    np.testing.assert_allclose(actual.get_ydata(), np.interp(log["time"], t, pose[:, 1]), atol=1e-12)
    gains, mass = cell(figure, 4, 0)
    for line, name in zip(gains.get_lines() + mass.get_lines(), ("d", "k", "m")):
        np.testing.assert_array_equal(line.get_ydata(), log[name], err_msg=name)
    np.testing.assert_array_equal(cell(figure, 5, 0)[0].get_lines()[0].get_ydata(), log["storage"])
    np.testing.assert_array_equal(cell(figure, 6, 0)[0].get_lines()[0].get_ydata(), log["power_gain"])
    assert cell(figure, 0, 0)[0].get_title() == f"high: first haptic primitive ({arm} arm)"
    # The primitive starts with state 3 (I_l M_r): the right arm, on the recorded clock.
    assert arm == "right" and log["time"][0] > 10.0


# --- experiment benchmark --------------------------------------------------------------------------

def test_experiment_benchmark_figures_agree_with_their_file_and_figure(tmp_path, monkeypatch):
    demo = tmp_path / "demo.h5"
    with h5py.File(demo, "w") as f:  # the trial double only hashes it
        f.create_dataset("content", data=np.frombuffer(b"bench", dtype=np.uint8))
    drawn = spy_on_figures(monkeypatch)
    monkeypatch.syspath_prepend(str(TESTS))
    stdout = in_process(["experiment", "benchmark", "--demo", str(demo), "--trials", "3", "--worker-counts", "1,2",
                         "--trial-function", "experiment_trial_double:wall_insertion_trial",
                         "--out", str(tmp_path / "bench")])
    figures = json.loads(stdout)
    assert figures == json.loads((tmp_path / "bench" / "benchmark.json").read_text())
    assert figures["trial_function"] == "experiment_trial_double.wall_insertion_trial"
    assert (figures["trials"], figures["condition"]) == (3, "normal")
    for workers in (1, 2):
        assert figures[f"trials_per_hour_{workers}_workers"] == pytest.approx(
            3 / figures[f"wall_s_{workers}_workers"] * 3600.0, rel=1e-12)
        assert figures[f"speedup_{workers}_workers"] == pytest.approx(
            figures[f"trials_per_hour_{workers}_workers"] / figures["trials_per_hour_1_workers"], rel=1e-12)
        assert 0 < figures[f"mean_trial_cpu_s_{workers}_workers"]
    assert figures["cpu_bound_speedup_2_workers"] == pytest.approx(
        2 * figures["mean_trial_cpu_s_1_workers"] / figures["mean_trial_cpu_s_2_workers"], rel=1e-12)
    (figure,) = drawn["plot_benchmark"]
    assert_written(figure, tmp_path / "bench" / "benchmark.png", dpi=110)
    (bars,) = figure.axes[0].containers
    assert [bar.get_height() for bar in bars] == [figures["trials_per_hour_1_workers"],
                                                 figures["trials_per_hour_2_workers"]]


# --- demo record, replay --------------------------------------------------------------------------

def test_demo_record_to_completion_is_the_sessions_demonstration(demo_recording, demo_path, tmp_path):
    """`dlomimic demo record --seed 0` records the same streams as the library call behind the
    session's demonstration (the virtual operator is deterministic), and prints what the file holds."""
    from dlomimic.experiments.trials import demo_digest

    out = tmp_path / "demo.h5"
    process = dlomimic_command("demo", "record", "--out", out, "--quiet")
    assert process.returncode == 0, process.stderr  # 0: both constraints reached
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.h5"]  # the partial file renamed into place
    assert demo_digest(out) == demo_digest(demo_path)
    summary = dlomimic.inspect_recording(out)
    lines = process.stdout.splitlines()
    assert lines[0] == f"demonstration: {out}"
    assert lines[1] == f"  duration      {summary.duration + 0.001:.1f} s ({summary.samples} samples at 1 kHz)"
    assert lines[3].startswith(f"  file size     {out.stat().st_size / 1e6:.1f} MB")
    events = [f"{e.arm} {e.kind} {e.t:.1f} s" for e in demo_recording.events]
    assert lines[4] == "  grasp events  " + ", ".join(events)
    assert [(e.arm, e.kind) for e in summary.events] == [(e.arm, e.kind) for e in demo_recording.events]
    assert lines[5:] == ["  constraint 1  reached", "  constraint 2  reached"]
    assert (summary.constraint_1, summary.constraint_2) == (True, True)


def test_replay_of_a_moving_demonstration_follows_it(demo_path):
    """The first 21 s (the left grasp and lift, the right's grasp and hand-over carry) replayed open
    loop: the replayed hands stay within a tenth of the way the recorded hands travel."""
    seconds = 21.0
    process = dlomimic_command("replay", demo_path, "--seconds", seconds, "--json")
    assert process.returncode == 0, process.stderr
    report = json.loads(process.stdout)
    assert report["path"] == str(demo_path) and report["duration"] == seconds and report["fault"] == ""
    demo = dlomimic.Demonstration.load(demo_path)
    n = int(seconds * 1000)
    for arm in ("left", "right"):
        position = demo.arm(arm).pose[:n, :3]
        travel = np.linalg.norm(np.diff(position, axis=0), axis=1).sum()
        spread = np.linalg.norm(position - position[0], axis=1).max()
        assert travel > 0.3 and spread > 0.15, (arm, travel, spread)  # the hands moved
        deviation = report["deviation"][arm]
        assert 0 <= deviation["mean"] <= deviation["max"] < 0.1 * spread, (arm, deviation, spread)
    assert report["constraints"] == [False, False]  # the first insertion comes after 21 s
    assert report["wall_time"] > 0


# --- dlomimic bench -------------------------------------------------------------------------------

def bench_with(name: str, *options) -> dict:
    process = dlomimic_command("bench", name, "--json", *options)
    assert process.returncode == 0, process.stderr
    return json.loads(process.stdout)


def bench(name: str) -> dict:
    return bench_with(name)


def test_bench_recording_figures_are_consistent():
    figures = bench("recording")
    assert 0 < figures["segment_120s_1kHz_ms_min"] <= figures["segment_120s_1kHz_ms_median"]
    assert figures["segment_target_under_5ms"] == (figures["segment_120s_1kHz_ms_min"] < 5.0)
    # MB/s over the real-time factor is the file's MB per second of recording.
    assert figures["append_block_MB_per_s"] / figures["append_block_realtime_factor"] * 60.0 == pytest.approx(
        figures["file_MB_per_minute_1kHz"], rel=1e-12)
    assert figures["append_one_sample_us"] > 0


def test_bench_text_output_is_the_figures_line_by_line():
    process = dlomimic_command("bench", "recording")
    assert process.returncode == 0, process.stderr
    printed = dict(line.split(None, 1) for line in process.stdout.splitlines())
    assert set(printed) == {"segment_120s_1kHz_ms_min", "segment_120s_1kHz_ms_median", "segment_target_under_5ms",
                            "file_MB_per_minute_1kHz", "append_block_MB_per_s", "append_block_realtime_factor",
                            "append_one_sample_us"}
    value = {key: float(text) for key, text in printed.items() if key != "segment_target_under_5ms"}
    assert value["append_block_MB_per_s"] / value["append_block_realtime_factor"] * 60.0 == pytest.approx(
        value["file_MB_per_minute_1kHz"], rel=2e-3)  # four significant digits each
    assert printed["segment_target_under_5ms"] == str(value["segment_120s_1kHz_ms_min"] < 5.0)


def test_bench_render_figures_are_consistent():
    figures = bench("render")
    params = dlomimic.simulation.SceneParams()
    assert figures["image"] == f"{params.camera_width}x{params.camera_height}"
    assert 0 < figures["rgbd_frame_ms_min"] <= figures["rgbd_frame_ms_median"]
    assert figures["first_frame_with_context_ms"] > 0 and figures["detect_marker_ms_median"] > 0


def test_bench_sim_figures_are_consistent():
    figures = bench("sim")
    period_us = 1e6 * dlomimic.simulation.Simulator().timestep
    assert figures["control_overhead"] == pytest.approx(figures["control_cycle_us"] / figures["bare_mj_step_us"] - 1,
                                                        rel=1e-12)
    assert figures["target_overhead_at_most_10pct"] == (figures["control_cycle_us"] <= 1.1 * figures["bare_mj_step_us"])
    assert figures["real_time_factor"] == pytest.approx(period_us / figures["control_cycle_us"], rel=1e-12)
    assert figures["steps"] == 3000 and figures["contacts"] >= 0
    assert 0 < figures["ik_us_per_arm"] < figures["control_cycle_us"]
    assert figures["rgbd_frame_ms_median"] > 0


def test_bench_teleop_figures_are_consistent():
    figures = bench("teleop")
    assert figures["teleop_over_bare_physics"] == pytest.approx(
        figures["teleop_us_per_cycle"] / figures["bare_mj_step_us"], rel=1e-12)
    assert figures["teleop_real_time_factor"] == pytest.approx(1000.0 / figures["teleop_us_per_cycle"], rel=1e-12)
    assert figures["coupling_step_python_call_us"] > 0


def test_bench_robot_figures_are_consistent():
    figures = bench("robot")
    assert figures["python_wrapper_cost_us_per_cycle"] == pytest.approx(
        figures["sim_robot_wrapped_us_per_cycle"] - figures["sim_robot_direct_us_per_cycle"], rel=1e-12, abs=1e-12)
    assert figures["python_robot_us_per_cycle"] > 0 and figures["sim_robot_direct_us_per_cycle"] > 0


def test_bench_execution_profile_adds_up(demo_path, tmp_path):
    """`bench execution --record` on the first 20 s of the session's demonstration (its first grasps
    and hand-over: a complete plan of three states, a short execution): the parts, the stages and the
    recording account for the execution they profile."""
    from dlomimic.recording import ARM_DATASETS

    demo = dlomimic.Demonstration.load(demo_path)
    n = 20000
    arm = lambda name: {k: getattr(demo.arm(name), k)[:n] for k in ARM_DATASETS}  # noqa: E731
    short = tmp_path / "short.h5"
    dlomimic.Demonstration.from_arrays(demo.t[:n], arm("left"), arm("right"), demo.base_pose[:n],
                                       demo.testbed_pose[:n], demo.scene_json, rate_hz=demo.rate_hz).save(short)
    assert dlomimic.extract_plan(dlomimic.Demonstration.load(short)).states() == ["I_l I_r", "G_l I_r", "S_l G_r"]
    figures = bench_with("execution", "--demo", short, "--record", "--perception", "oracle")
    assert (figures["demonstration"], figures["condition"], figures["seed"], figures["perception"]) == (
        str(short), "normal", 0, "oracle")
    assert figures["outcome"] == {"reason": "done", "constraint_1": False, "constraint_2": False, "peak_force": 0.0}
    robot, wall = figures["robot_time_s"], figures["wall_time_s"]
    assert figures["recorded"]["samples"] == round(robot * 1000.0)  # one recorded sample per 1 ms cycle
    assert figures["us_per_cycle"] * figures["recorded"]["samples"] / 1e6 == pytest.approx(wall, rel=1e-9)
    assert figures["real_time_factor"] == pytest.approx(robot / wall, rel=1e-12)
    parts = figures["parts_s"]
    assert figures["parts_share"] == pytest.approx({k: v / wall for k, v in parts.items()}, rel=1e-12)
    stages = figures["physics_stages_s"]
    assert sum(v for k, v in stages.items() if "/" not in k) == pytest.approx(parts["physics"], rel=1e-9)
    assert figures["physics_stages_share_of_physics"] == pytest.approx(
        {k: v / parts["physics"] for k, v in stages.items()}, rel=1e-12)
    assert figures["vision"]["grasps"] == 2  # the plan's two grasps, one look each
    assert 0 < figures["cpu_s"] and figures["recorded"]["file_mb"] > 0
