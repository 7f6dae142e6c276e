"""The `dlomimic` command as a user runs it (subprocesses): one error line and exit status 2 for
every command, --debug for the traceback, values checked before they reach C++, strict JSON,
recordings never overwritten and kept under their temporary name when interrupted."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from child_signals import default_sigint
from dlomimic.cli.values import SEED_MAX
from dlomimic.strict_json import json_safe, json_text

TESTS = Path(__file__).resolve().parent
DLOMIMIC = [sys.executable, "-m", "dlomimic.cli"]


def dlomimic(*args, cwd=None, timeout=120, env=None):
    environment = dict(os.environ, PYTHONPATH=str(TESTS), **(env or {}))
    return subprocess.run([*DLOMIMIC, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout, env=environment)


def error_line(process) -> str:
    """The one line a failed command prints on stderr, after checking that there is just one."""
    lines = process.stderr.splitlines()
    assert len(lines) == 1, process.stderr
    return lines[0]


@pytest.fixture(scope="module")
def synthetic_demo(tmp_path_factory) -> Path:
    from synthetic_demo import synthetic_demonstration

    path = tmp_path_factory.mktemp("cli") / "synthetic.h5"
    synthetic_demonstration().save(path)
    return path


@pytest.fixture(scope="module")
def resting_demo(tmp_path_factory) -> Path:
    """0.3 s of both arms resting at the default scene's home poses (a replay that finds nothing
    to do), with the default scene."""
    import dlomimic
    from dlomimic.simulation import simulator as sim

    simulator = sim.Simulator(sim.SceneParams())
    n = 300
    pose = {arm: np.tile(np.asarray(simulator.ee_pose(arm)), (n, 1)) for arm in ("left", "right")}
    arm = lambda name: {"pose": pose[name], "wrench": np.zeros((n, 6)), "gripper": np.full(n, 0.08),
                        "gripper_command": np.zeros(n), "grasp_point": np.zeros(n),
                        "joint_positions": np.zeros((n, 7))}
    base = np.tile([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (n, 1))
    demo = dlomimic.Demonstration.from_arrays(np.arange(n) * 0.001, arm("left"), arm("right"), base, base,
                                              json.dumps(sim.SceneParams().to_dict()))
    path = tmp_path_factory.mktemp("cli") / "resting.h5"
    demo.save(path)
    return path


# --- one error path for every command ------------------------------------------------------------

@pytest.mark.parametrize("command, text", [
    (["plan", "{missing}"], "dlomimic plan: {missing}: no such file"),
    (["replay", "{missing}"], "dlomimic replay: {missing}: no such file"),
    (["execute", "{missing}"], "dlomimic execute: {missing}: no such file"),
    # h5py's message for a folder holds a newline (a ctime): still one line, for every command
    (["execute", "{tmp}"], "dlomimic execute: {tmp}: not a readable HDF5 demonstration file"),
    (["plan", "{tmp}"], "dlomimic plan: {tmp}: not a readable HDF5 demonstration file"),
    (["run", "--demo", "{missing}", "--out", "{tmp}/out"], "dlomimic run: {missing}: no such file"),
    (["experiment", "table2", "--demo", "{missing}", "--out", "{tmp}/t2"],
     "dlomimic experiment table2: cannot read the demonstration '{missing}'"),
    (["experiment", "fig6", "--demo", "{missing}", "--out", "{tmp}/f6"],
     "dlomimic experiment fig6: {missing}: no such file"),
    (["scene", "--json", "--params", "{missing}"], "dlomimic scene: {missing}: No such file or directory"),
    (["demo", "record", "--out", "{tmp}/file.txt/demo.h5"],
     "dlomimic demo: {tmp}/file.txt/demo.h5: cannot create its folder, {tmp}/file.txt is a file"),
])
def test_every_command_fails_with_one_line_and_status_2(tmp_path, command, text):
    missing = tmp_path / "missing.h5"
    (tmp_path / "file.txt").write_text("a file where a folder should be")
    fill = lambda s: s.format(missing=missing, tmp=tmp_path)
    process = dlomimic(*map(fill, command))
    assert process.returncode == 2, process.stderr
    assert error_line(process).startswith(fill(text)), process.stderr


def test_debug_shows_the_traceback(tmp_path):
    missing = tmp_path / "missing.h5"
    quiet = dlomimic("plan", missing)
    assert quiet.returncode == 2 and "Traceback" not in quiet.stderr
    for args in (["--debug", "plan", missing], ["plan", missing, "--debug"]):
        loud = dlomimic(*args)
        assert loud.returncode == 1, loud.stderr  # the interpreter's status for an uncaught exception
        assert "Traceback (most recent call last)" in loud.stderr
        assert loud.stderr.rstrip().splitlines()[-1] == f"dlomimic.recording.schema.DemonstrationError: {missing}: no such file"


def test_a_damaged_demonstration_is_one_line_too(tmp_path, synthetic_demo):
    damaged = tmp_path / "damaged.h5"
    data = bytearray(synthetic_demo.read_bytes())
    data[2000:4000] = bytes(2000)  # object headers / B-tree nodes: metadata damage
    damaged.write_bytes(bytes(data))
    for command in (["plan", damaged], ["execute", damaged], ["replay", damaged]):
        process = dlomimic(*command)
        assert process.returncode == 2, process.stderr
        line = error_line(process)
        assert line.startswith(f"dlomimic {command[0]}: {damaged}: "), line


# --- values are checked before they reach C++ ----------------------------------------------------

@pytest.mark.parametrize("args, text", [
    (["demo", "record", "--seed", "-1"], f"dlomimic demo: error: argument --seed: expected an integer seed in 0..{SEED_MAX}, got '-1'"),
    (["demo", "record", "--seed", "1.5"], f"argument --seed: expected an integer seed in 0..{SEED_MAX}, got '1.5'"),
    (["execute", "x.h5", "--seed", "99999999999999999999"],
     f"dlomimic execute: error: argument --seed: expected an integer seed in 0..{SEED_MAX}, got '99999999999999999999'"),
    (["run", "--seed", str(SEED_MAX + 1)], "dlomimic run: error: argument --seed: expected an integer seed"),
    (["experiment", "table2", "--demo", "x.h5", "--seed", "-3"], "dlomimic experiment table2: error: argument --seed:"),
    (["experiment", "table2", "--demo", "x.h5", "--trials", "0"], "argument --trials: expected an integer >= 1, got '0'"),
    (["experiment", "table2", "--demo", "x.h5", "--workers", "two"], "argument --workers: expected an integer >= 1, got 'two'"),
    (["replay", "x.h5", "--seconds", "-1"], "dlomimic replay: error: argument --seconds: expected a finite number of seconds > 0, got '-1'"),
    (["replay", "x.h5", "--seconds", "0"], "argument --seconds: expected a finite number of seconds > 0, got '0'"),
    (["replay", "x.h5", "--seconds", "nan"], "argument --seconds: expected a finite number of seconds > 0, got 'nan'"),
    (["replay", "x.h5", "--seconds", "inf"], "argument --seconds: expected a finite number of seconds > 0, got 'inf'"),
    (["execute", "x.h5", "--base-error", "-0.01"], "argument --base-error: expected a finite number >= 0, got '-0.01'"),
    (["plan", "x.h5", "--min-duration", "nan"], "argument --min-duration: expected a finite number >= 0, got 'nan'"),
    (["execute", "x.h5", "--internal-force-band", "10,-10"],
     "dlomimic execute: error: argument --internal-force-band: expected LO,HI: two finite forces [N] with LO <= HI, "
     "got '10,-10'"),
    (["execute", "x.h5", "--internal-force-band", "-10"], "argument --internal-force-band: expected LO,HI: two finite "
     "forces [N] with LO <= HI, got '-10'"),
    (["experiment", "robustness", "--demo", "x.h5", "--internal-force-band", "-5,nan"],
     "argument --internal-force-band: expected LO,HI: two finite forces [N] with LO <= HI, got '-5,nan'"),
    (["execute", "x.h5", "--timeout", "0"], "dlomimic execute: error: argument --timeout: expected a finite number of "
     "seconds > 0, got '0'"),
    (["run", "--conditions", "normal,replay"], "dlomimic run: error: argument --conditions: conditions must be distinct "
     "values among zero,normal,high; got 'normal,replay'"),
    (["run", "--conditions", "high,high"], "argument --conditions: conditions must be distinct values"),
    (["nosuchcommand"], "dlomimic: error: argument COMMAND: invalid choice: 'nosuchcommand'"),
])
def test_bad_option_values_are_one_line_usage_errors(args, text):
    process = dlomimic(*args)
    assert process.returncode == 2, process.stderr
    line = error_line(process)
    assert text in line, line
    assert line.endswith("--help')"), line


def test_a_band_that_starts_with_a_minus_sign_is_a_value_not_an_option():
    from dlomimic.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["execute", "x.h5", "--internal-force-band", "-10,10", "--seed", "2"])
    assert args.internal_force_band == (-10.0, 10.0) and args.seed == 2
    assert parser.parse_args(["execute", "x.h5"]).internal_force_band is None
    for command in (["table2"], ["robustness", "--direction", "x-"]):
        args = parser.parse_args(["experiment", *command, "--demo", "d.h5", "--internal-force-band", "-2.5e1,1e1"])
        assert args.internal_force_band == (-25.0, 10.0)


def test_settle_reaches_the_control_options_of_execute_and_the_experiments():
    from dlomimic.cli import build_parser
    from dlomimic.cli.options import control_options

    parser = build_parser()
    assert control_options(parser.parse_args(["execute", "x.h5", "--settle"])).settle is True
    assert control_options(parser.parse_args(["execute", "x.h5"])).settle is None  # the runner's own: off
    args = parser.parse_args(["experiment", "robustness", "--demo", "d.h5", "--settle"])
    assert control_options(args).runner_params_for("normal").settle.enabled


@pytest.mark.parametrize("setting, text", [
    ("tube_mass=abc", 'dlomimic scene: SceneParams.tube_mass must be a finite number, got "abc"'),
    ("tube_segments=2.5", "dlomimic scene: SceneParams.tube_segments must be an integer, got 2.5"),
    ("tube_segments=true", "dlomimic scene: SceneParams.tube_segments must be an integer, got true"),
    ("tube_mass=NaN", "dlomimic scene: SceneParams.tube_mass must be a finite number, got NaN"),
    ("no_such_field=1", "dlomimic scene: unknown SceneParams field 'no_such_field'; valid: "),
    ("tube_mass", "dlomimic scene: --set expects field=value, got 'tube_mass'"),
])
def test_scene_values_are_checked_by_type(setting, text):
    process = dlomimic("scene", "--json", "--set", setting)
    assert process.returncode == 2, process.stderr
    assert error_line(process).startswith(text), process.stderr


def test_scene_accepts_well_typed_values():
    process = dlomimic("scene", "--json", "--set", "tube_mass=0.3", "--set", "tube_segments=24")
    assert process.returncode == 0, process.stderr
    facts = json.loads(process.stdout)
    assert facts["params"]["tube_mass"] == 0.3 and facts["tube"]["segments"] == 24


# --- JSON output is strict JSON ------------------------------------------------------------------

def _strict(text: str):
    def reject(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=reject)


def test_json_safe_replaces_non_finite_numbers():
    value = {"a": math.nan, "b": [1.0, math.inf, -math.inf], "c": np.float64("nan"), "d": np.array([1.5, np.nan]),
             "e": (np.int64(3), "text"), "f": True}
    assert json_safe(value) == {"a": None, "b": [1.0, None, None], "c": None, "d": [1.5, None],
                                "e": [3, "text"], "f": True}
    assert _strict(json_text(value)) == json_safe(value)


def test_replay_json_is_strict_json(resting_demo):
    process = dlomimic("replay", resting_demo, "--seconds", "0.0001", "--json")
    assert process.returncode == 0, process.stderr
    report = _strict(process.stdout)
    assert report["duration"] == 0.001  # at least one sample is replayed
    assert report["deviation"]["left"]["max"] < 0.01


# --- recordings are never overwritten, and kept when interrupted -----------------------------------

def test_demo_record_refuses_an_existing_file_at_once(tmp_path):
    target = tmp_path / "existing.h5"
    target.write_bytes(b"an earlier recording")
    start = time.monotonic()
    process = dlomimic("demo", "record", "--out", target)
    assert time.monotonic() - start < 20  # before the simulation starts, not after a minute
    assert process.returncode == 2
    assert error_line(process) == (f"dlomimic demo: {target} exists; refusing to overwrite it (use --overwrite, "
                                   "or overwrite=True, to replace it)")
    assert target.read_bytes() == b"an earlier recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing.h5"]


def test_execute_and_run_refuse_existing_recordings(tmp_path, synthetic_demo):
    target = tmp_path / "execution.h5"
    target.write_bytes(b"keep me")
    process = dlomimic("execute", synthetic_demo, "--record", target)
    assert process.returncode == 2
    assert error_line(process).startswith(f"dlomimic execute: {target} exists; refusing to overwrite it")
    out = tmp_path / "out"
    out.mkdir()
    (out / "execution_normal.h5").write_bytes(b"keep me too")
    process = dlomimic("run", "--demo", synthetic_demo, "--out", out)
    assert process.returncode == 2
    assert error_line(process).startswith(f"dlomimic run: {out / 'execution_normal.h5'} exists; refusing")
    assert target.read_bytes() == b"keep me" and (out / "execution_normal.h5").read_bytes() == b"keep me too"


def _interrupt_recording(tmp_path, *extra):
    """Starts `dlomimic demo record`, sends SIGINT once its temporary file holds committed
    samples; returns (process, stderr, seconds from SIGINT to exit)."""
    target = tmp_path / "demo.h5"
    partial = tmp_path / "demo.partial.h5"
    process = subprocess.Popen([*DLOMIMIC, "demo", "record", "--quiet", "--out", str(target), *extra],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (partial.exists() and partial.stat().st_size > 2_000_000):
        time.sleep(0.2)
    assert partial.exists(), "the recording never started"
    sent = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    return process, stderr, time.monotonic() - sent


def test_ctrl_c_keeps_the_recording_under_its_temporary_name(tmp_path):
    import dlomimic

    earlier = tmp_path / "demo.h5"
    earlier.write_bytes(b"the earlier demonstration")
    process, stderr, seconds = _interrupt_recording(tmp_path, "--overwrite")
    partial = tmp_path / "demo.partial.h5"
    assert process.returncode == 130, stderr
    assert seconds < 10, seconds
    lines = stderr.splitlines()
    assert lines == [f"dlomimic demo: interrupted; the unfinished recording is kept in {partial} "
                     "(dlomimic.Demonstration.load reads it)"], stderr
    # --overwrite replaces the target only when a recording is complete: the earlier one is intact.
    assert earlier.read_bytes() == b"the earlier demonstration"
    with pytest.warns(dlomimic.recording.DemonstrationRecoveredWarning, match="the recording was interrupted"):
        demo = dlomimic.Demonstration.load(partial)
    assert demo.recovered is not None and demo.duration > 1.0
    print(f"\nCtrl-C of demo record: exit after {seconds:.2f} s, {demo.duration:.1f} s kept in {partial.name}")


def test_execute_replay_runs_the_replay_baseline(monkeypatch, capsys):
    """`dlomimic execute --replay` is Table II's replay row: ControlOptions(replay=True), the rest
    of the options as given; without the flag the admittance runs."""
    import dlomimic.execution.simulated
    from dlomimic.cli import main

    seen = []

    class Stop(Exception):
        pass

    def fake_execute(demo, condition, seed, *, perturbation=None, control=None, run=None, scene=None, hooks=()):
        seen.append((demo, condition, seed, control))
        raise Stop

    monkeypatch.setattr(dlomimic.execution.simulated, "execute", fake_execute)
    for argv in (["execute", "d.h5", "--replay", "--seed", "3", "--grasp-retries", "1"], ["execute", "d.h5"]):
        with pytest.raises(Stop):
            main(argv)
    (_, condition, seed, replayed), (_, _, _, admittance) = seen
    assert (condition, seed, replayed.replay, replayed.grasp_retries) == ("normal", 3, True, 1)
    assert admittance.replay is False
