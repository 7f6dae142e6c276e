"""Write faults in every writer: `demo record`, run_plan's recording, an experiment's trial line and
`render`. A full disk (a small tmpfs; skipped where mounting is not permitted) or an injected write
failure gives one line on stderr naming the file and saying "no space left on device", exit
status 2, no crash; a recording is kept and loadable up to its last commit, no trial line is torn,
run_plan holds the arms first."""
import errno
import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic import ArmState, RobotInterface, run_plan
from dlomimic.simulation import simulator as sim
from dlomimic.core import IdleSpec, TaskPlan
from dlomimic.recording import STREAMS, DemonstrationWriter

NO_SPACE = "no space left on device"
POSE = np.r_[0.4, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0]


def mount_tmpfs(folder, size):
    folder.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True,
                          text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({done.stderr.strip() or 'mount failed'})")
    return folder


@pytest.fixture
def full_disk(tmp_path):
    """A 512 KiB tmpfs (root only)."""
    yield mount_tmpfs(tmp_path / "small", "512k")
    subprocess.run(["umount", "-l", str(tmp_path / "small")], check=False)


@pytest.fixture
def four_megabytes(tmp_path):
    """A 4 MiB tmpfs: a demonstration commits a few seconds into it, then fills it."""
    yield mount_tmpfs(tmp_path / "small", "4m")
    subprocess.run(["umount", "-l", str(tmp_path / "small")], check=False)


def block(n, t0):
    out = {}
    for path, cols in STREAMS:
        out[path] = np.zeros((n,) if cols is None else (n, cols))
    for path in ("left/pose", "right/pose", "base_pose", "testbed_pose"):
        out[path][:] = POSE
    out["t"] = t0 + 0.001 * np.arange(1, n + 1)
    return out


def fill(writer, limit=200, t=0.0):
    """Appends 1 s blocks from time t until the writer fails; returns the error."""
    for _ in range(limit):
        try:
            writer.append_block(block(1000, t))
        except OSError as error:
            return error
        t += 1.0
    raise AssertionError("the disk never filled")


def check_error(error, path):
    assert error.errno == errno.ENOSPC and NO_SPACE in str(error) and str(path) in str(error)
    assert "\n" not in str(error)


def failing_flush(after):
    """h5py.Dataset.flush raising ENOSPC from its `after`-th call on (an injected write failure)."""
    original, calls = h5py.Dataset.flush, [0]

    def flush(dataset):
        calls[0] += 1
        if calls[0] >= after:
            raise OSError(errno.ENOSPC, "Can't write data (injected)")
        return original(dataset)

    return flush


# ---- the demonstration writer -----------------------------------------------------------------------
def test_a_full_disk_stops_the_writer_with_the_file_named_and_keeps_the_committed_samples(full_disk):
    writer = DemonstrationWriter(full_disk / "demo.h5", "{}")
    error = fill(writer)
    check_error(error, writer.partial_path)
    committed = writer.samples_committed
    assert committed > 0
    with pytest.raises(OSError, match=NO_SPACE):  # and again, not a crash, on any later call
        writer.append_block(block(10, 1000.0))
    writer.close(complete=False)
    with pytest.warns(dlomimic.recording.DemonstrationRecoveredWarning, match="interrupted"):
        recorded = dlomimic.Demonstration.load(writer.partial_path)
    assert len(recorded.t) == committed
    np.testing.assert_allclose(recorded.t, 0.001 * np.arange(1, committed + 1))


def test_a_full_disk_in_a_process_ends_it_without_a_crash(full_disk):
    """The HDF5 failure used to crash the interpreter's exit (SIGSEGV in H5_term_library)."""
    code = ("import sys; sys.path.insert(0, sys.argv[2]); from test_write_faults import fill; "
            "from dlomimic.recording import DemonstrationWriter; "
            "w = DemonstrationWriter(sys.argv[1], '{}'); e = fill(w); print(e)")
    done = subprocess.run([sys.executable, "-c", code, str(full_disk / "demo.h5"), os.path.dirname(__file__)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert NO_SPACE in done.stdout and "Traceback" not in done.stderr


def test_an_injected_write_failure_is_the_same_error(tmp_path, monkeypatch):
    writer = DemonstrationWriter(tmp_path / "demo.h5", "{}")
    writer.append_block(block(1000, 0.0))
    monkeypatch.setattr(h5py.Dataset, "flush", failing_flush(after=3))
    error = fill(writer, t=1.0)
    check_error(error, writer.partial_path)
    monkeypatch.undo()
    writer.close(complete=False)
    with pytest.warns(dlomimic.recording.DemonstrationRecoveredWarning):
        assert len(dlomimic.Demonstration.load(writer.partial_path).t) == 1000


def test_demo_record_onto_a_full_disk_is_one_line_and_status_2(four_megabytes):
    full_disk = four_megabytes
    out = full_disk / "demo.h5"
    done = subprocess.run([sys.executable, "-m", "dlomimic", "demo", "record", "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and NO_SPACE in lines[0] and str(full_disk / "demo.partial.h5") in lines[0], lines
    with pytest.warns(dlomimic.recording.DemonstrationRecoveredWarning, match="interrupted"):
        recorded = dlomimic.Demonstration.load(full_disk / "demo.partial.h5")
    assert len(recorded.t) >= 1000 and len(recorded.t) % 1000 == 0  # whole commits, one second each


# ---- run_plan's recording -------------------------------------------------------------------------
class StillRobot(RobotInterface):
    """A kinematic robot: each arm is where it was last commanded, plus a drift of 1 um per cycle
    along x (so a hold, at the current pose, differs from the last motion command); logs every
    pose command with the cycle it came in."""

    def __init__(self):
        super().__init__()
        self.k, self.commands = 0, []
        self.command = {"left": POSE.copy(), "right": POSE.copy()}
        self.pose = dict(self.command)

    def time(self):
        return self.k * 0.001

    def period(self):
        return 0.001

    def state(self, arm):
        return ArmState(pose=self.pose[arm], wrench=np.zeros(6), gripper_opening=0.08)

    def testbed_pose_estimate(self):
        return POSE

    def command_pose(self, arm, pose):
        self.command[arm] = np.asarray(pose).copy()
        self.commands.append((self.k, arm, self.command[arm]))

    def command_gripper(self, arm, force):
        pass

    def step(self):
        self.k += 1
        self.pose = {arm: self.command[arm] + np.r_[1e-6, 0, 0, 0, 0, 0, 0] for arm in self.command}

    def fault(self):
        return ""


def idle_plan(metres):
    """Both arms move `metres` up to their rest poses (a kinematic robot: as far as it takes)."""
    plan = TaskPlan()
    rest = POSE + np.r_[0.0, 0.0, metres, 0, 0, 0, 0]
    plan.add_step(0.0, 1.0, IdleSpec(rest=rest), IdleSpec(rest=rest))
    return plan


def check_held_then_raised(robot, error, partial):
    check_error(error, partial)
    last = [c for c in robot.commands if c[0] == robot.k]
    assert {arm for _, arm, _ in last[-2:]} == {"left", "right"}
    for _, arm, pose in last[-2:]:  # the hold: where the arm was when the write failed
        np.testing.assert_array_equal(pose, robot.pose[arm])
    with pytest.warns(dlomimic.recording.DemonstrationRecoveredWarning, match="interrupted"):
        recorded = dlomimic.Demonstration.load(partial)
    assert 0 < len(recorded.t) <= robot.k and len(recorded.t) % 1000 == 0  # whole commits


def test_a_full_disk_during_run_plan_holds_the_arms_and_keeps_the_recording(full_disk):
    robot = StillRobot()
    with pytest.raises(OSError) as raised:
        run_plan(idle_plan(20.0), robot, _NoLook(), options=dlomimic.SessionOptions(record=full_disk / "run.h5"),
                 scene=sim.SceneParams())
    check_held_then_raised(robot, raised.value, full_disk / "run.partial.h5")


def test_an_injected_write_failure_during_run_plan_holds_the_arms(tmp_path, monkeypatch):
    robot = StillRobot()
    monkeypatch.setattr(h5py.Dataset, "flush", failing_flush(after=40))
    with pytest.raises(OSError) as raised:
        run_plan(idle_plan(20.0), robot, _NoLook(), options=dlomimic.SessionOptions(record=tmp_path / "run.h5"),
                 scene=sim.SceneParams())
    monkeypatch.undo()
    check_held_then_raised(robot, raised.value, tmp_path / "run.partial.h5")


class _NoLook:
    def locate(self, arm, spec):
        raise AssertionError("no grasp in an idle plan")


# ---- an experiment's trial line -------------------------------------------------------------------------
def test_a_trial_line_is_never_torn_on_a_full_disk(full_disk):
    from dlomimic.experiments.cache import append_line

    path = full_disk / "trials.jsonl"
    line = (json.dumps({"key": "x" * 1000, "result": {}}) + "\n").encode()
    written = 0
    with pytest.raises(OSError) as raised:
        for _ in range(10000):
            append_line(path, line)
            written += 1
    check_error(raised.value, path)
    assert raised.value.filename == str(path)
    data = path.read_bytes()
    assert data == line * written  # whole lines only


def test_an_experiment_on_a_full_disk_stops_with_the_trials_file_named_and_its_lines_whole(full_disk):
    """run_trials (what every experiment runs) with a trial double: the trial line that does not fit
    stops the run with the OSError, every line before it is a whole, loadable trial."""
    from dlomimic.experiments.cache import TrialCache
    from dlomimic.experiments.executors import run_trials
    from dlomimic.experiments.trials import TrialSpec

    def trial(spec):
        return {"constraint_1": True, "constraint_2": True, "padding": "x" * 4000, "seed": spec.seed}

    specs = [TrialSpec(demo="demo.h5", condition="normal", seed=seed) for seed in range(1000)]
    cache = full_disk / "out" / "trials.jsonl"
    with pytest.raises(OSError) as raised:
        run_trials(specs, trial, cache=cache)
    check_error(raised.value, cache)
    kept = TrialCache(cache)  # reads back without a torn-line warning
    assert 0 < len(kept) < len(specs)
    assert cache.read_bytes().endswith(b"\n")


def test_an_injected_short_write_of_a_trial_line_is_cut_off(tmp_path, monkeypatch):
    from dlomimic.experiments import cache

    path = tmp_path / "trials.jsonl"
    cache.append_line(path, b'{"key": "a", "result": {}}\n')
    real_write = os.write

    def half_then_full(fd, data):
        if len(data) > 4:
            real_write(fd, bytes(data[:len(data) // 2]))
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    monkeypatch.setattr(cache.os, "write", half_then_full)
    with pytest.raises(OSError, match=NO_SPACE):
        cache.append_line(path, b'{"key": "b", "result": {}}\n')
    monkeypatch.undo()
    assert path.read_bytes() == b'{"key": "a", "result": {}}\n'


# ---- render -------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def lift(tmp_path_factory):
    from dlomimic.simulation import simulator as sim
    from dlomimic.perception import OracleLocator

    path = tmp_path_factory.mktemp("render") / "lift.h5"
    simulator = sim.Simulator(sim.SceneParams())
    plan = sim.grasp_and_lift_plan(simulator, duration=0.5)
    dlomimic.run_plan(plan, sim.SimRobot(simulator), OracleLocator(simulator),
                      scene=json.dumps(simulator.params.to_dict(), sort_keys=True),
                      options=dlomimic.SessionOptions(record=path))
    return path


def filler(folder):
    """Fills `folder`'s file system to the last byte."""
    with open(folder / "ballast", "wb") as stream:
        try:
            while True:
                stream.write(b"\0" * 65536)
                stream.flush()
        except OSError:
            pass


@pytest.mark.parametrize("what", [["--frame", "1.0"], []])
def test_render_onto_a_full_disk_is_one_line_and_status_2(lift, full_disk, what):
    filler(full_disk)
    out = full_disk / ("still.png" if what else "clip.mp4")
    done = subprocess.run([sys.executable, "-m", "dlomimic", "render", str(lift), "--out", str(out), *what,
                           "--width", "160", "--height", "120"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and NO_SPACE in lines[0] and str(out) in lines[0], lines
    assert not out.exists()


def test_an_injected_failure_of_the_video_writer_is_the_same_error(lift, tmp_path, monkeypatch):
    """OpenCV's video writer reports nothing: a clip that does not read back whole is the error,
    "no space left on device" when its folder has (here: is made to look as if it had) less than
    1 MiB left."""
    import cv2

    from dlomimic.simulation import render

    class Silent:  # writes nothing and says nothing, as cv2.VideoWriter after a write failed
        def __init__(self, out, *args):
            open(out, "wb").close()

        def isOpened(self):
            return True

        def write(self, frame):
            pass

        def release(self):
            pass

    monkeypatch.setattr(cv2, "VideoWriter", Silent)
    monkeypatch.setattr(render.os, "statvfs", lambda path: os.statvfs_result((4096, 4096, 100, 0, 0, 10, 0, 0, 0, 255)))
    out = tmp_path / "clip.mp4"
    with pytest.raises(OSError, match=NO_SPACE) as raised:
        render.render_clip(lift, out, width=160, height=120, end=0.5)
    assert raised.value.filename == str(out) and "is incomplete" in str(raised.value)
    assert not out.exists()


def test_an_injected_failure_of_the_image_write_is_the_same_error(lift, tmp_path, monkeypatch):
    import builtins

    from dlomimic.simulation import render

    real_open = builtins.open

    class Full:
        def __init__(self, stream):
            self.stream = stream

        def write(self, data):
            self.stream.write(data[:10])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.stream.close()

    out = tmp_path / "still.png"
    monkeypatch.setattr(builtins, "open", lambda path, mode="r", *a, **k: Full(real_open(path, mode, *a, **k))
                        if str(path) == str(out) else real_open(path, mode, *a, **k))
    with pytest.raises(OSError, match=NO_SPACE) as raised:
        render.write_still(lift, 1.0, out, width=160, height=120)
    assert raised.value.filename == str(out)
    assert not out.exists()
