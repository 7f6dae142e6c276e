"""dlomimic.recording: the HDF5 demonstration file (docs/demonstration_format.md)."""
from __future__ import annotations

import importlib.util
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import dlomimic
from dlomimic.recording import (ARM_DATASETS, SCHEMA_VERSION, STREAMS, CameraStreams,
                                Demonstration, DemonstrationError,
                                DemonstrationRecoveredWarning, DemonstrationWriter, SimStreams)

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("demo_crash_writer", HERE / "demo_crash_writer.py")
crash_writer = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(crash_writer)

SCENE = {"tube_length": 1.25, "constraints": [{"x": 0.4}, {"x": 0.7}]}


def arrays(n=500, seed=0):
    rng = np.random.default_rng(seed)
    data = {"t": np.arange(n) / 1000.0}
    for path, cols in STREAMS:
        if path != "t":
            data[path] = rng.standard_normal((n,) if cols is None else (n, cols))
    return data


def demo_from(data, camera=None, sim=None, **kwargs):
    arm = lambda a: {k: data[f"{a}/{k}"] for k in ARM_DATASETS}  # noqa: E731
    return Demonstration.from_arrays(data["t"], arm("left"), arm("right"), data["base_pose"],
                                     data["testbed_pose"], SCENE, camera=camera, sim=sim, **kwargs)


def walk(f: h5py.File) -> dict:
    """Every dataset (dtype, shape, bytes) and attribute of a file, by path."""
    out = {"/": {k: f.attrs[k] for k in f.attrs}}

    def visit(name, obj):
        attrs = {k: obj.attrs[k] for k in obj.attrs}
        if isinstance(obj, h5py.Dataset):
            out[name] = (obj.dtype.str, obj.shape, obj[()].tobytes(), attrs)
        else:
            out[name] = attrs
    f.visititems(visit)
    return out


def test_round_trip_is_bitwise_lossless(tmp_path):
    rng = np.random.default_rng(3)
    camera = CameraStreams(t=np.array([0.0, 0.1, 0.2]),
                           rgb=rng.integers(0, 256, (3, 4, 5, 3), dtype=np.uint8),
                           depth=rng.uniform(0.3, 2.0, (3, 4, 5)).astype(np.float32))
    sim = SimStreams(t=np.array([0.0, 0.25]), tube_centerline=rng.standard_normal((2, 6, 3)),
                     attrs={"constraint_1": True, "constraint_2": False})
    data = arrays()
    demo = demo_from(data, camera=camera, sim=sim)
    demo.save(tmp_path / "a.h5")
    loaded = Demonstration.load(tmp_path / "a.h5")
    assert loaded.recovered is None
    for path, _ in STREAMS:
        assert loaded.stream(path).dtype == np.float64
        assert loaded.stream(path).tobytes() == data[path].tobytes(), path
    assert loaded.camera.rgb.tobytes() == camera.rgb.tobytes()
    assert loaded.camera.depth.dtype == np.float32 and loaded.camera.depth.tobytes() == camera.depth.tobytes()
    assert loaded.camera.t.tobytes() == camera.t.tobytes()
    assert loaded.sim.tube_centerline.tobytes() == sim.tube_centerline.tobytes()
    assert loaded.sim.attrs == {"constraint_1": True, "constraint_2": False}
    assert (loaded.scene, loaded.scene_json, loaded.rate_hz, loaded.created, loaded.dlomimic_version,
            loaded.schema_version) == (SCENE, demo.scene_json, 1000.0, demo.created, dlomimic.__version__,
                                       SCHEMA_VERSION)
    # Saving the loaded demonstration reproduces the file: every dataset and attribute.
    loaded.save(tmp_path / "b.h5")
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        wa, wb = walk(a), walk(b)
    assert wa.keys() == wb.keys()
    for key in wa:
        assert repr(wa[key]) == repr(wb[key]), key
    assert set(wa["/"]) == {"schema_version", "rate_hz", "dlomimic_version", "scene", "created", "complete"}


def test_typed_access_and_derived_values(tmp_path):
    data = arrays(n=2001)
    demo = demo_from(data)
    assert demo.left.pose.shape == (2001, 7) and demo.right.grasp_point.shape == (2001,)
    assert demo.base_pose.shape == (2001, 7) and demo.n_samples == 2001
    assert demo.duration == pytest.approx(2.0)
    assert demo.scene["constraints"][1]["x"] == 0.7
    assert demo.stream("right/joint_positions") is demo.right.joint_positions


def test_writer_records_samples_blocks_camera_and_ground_truth(tmp_path):
    data = arrays(n=2500, seed=5)
    path = tmp_path / "rec.h5"
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, (4, 6, 8, 3), dtype=np.uint8)
    depths = rng.uniform(0.5, 1.5, (4, 6, 8)).astype(np.float32)
    centerlines = rng.standard_normal((3, 5, 3))
    with DemonstrationWriter(path, SCENE, camera_rgb_shape=(6, 8), camera_depth_shape=(6, 8),
                             centerline_nodes=5) as writer:
        for i in range(300):  # one sample at a time ...
            writer.append({p: data[p][i] for p, _ in STREAMS})
        writer.append_block({p: data[p][300:1700] for p, _ in STREAMS})  # ... a large block ...
        for start in range(1700, 2500, 7):  # ... and small ones
            writer.append_block({p: data[p][start:min(start + 7, 2500)] for p, _ in STREAMS})
        for k in range(4):
            writer.append_camera(0.5 * k, rgb=frames[k], depth=depths[k])
        for k in range(3):
            writer.append_sim(0.7 * k, centerlines[k])
        writer.set_sim_attrs(constraint_1=True, constraint_2=True)
        assert writer.samples_written == 2500
    demo = Demonstration.load(path)
    assert demo.recovered is None
    for p, _ in STREAMS:
        assert demo.stream(p).tobytes() == data[p].tobytes(), p
    assert demo.camera.rgb.tobytes() == frames.tobytes() and demo.camera.depth.tobytes() == depths.tobytes()
    assert demo.sim.tube_centerline.tobytes() == centerlines.tobytes()
    assert demo.sim.attrs == {"constraint_1": True, "constraint_2": True}


def test_writer_commits_at_least_once_per_second_of_recorded_time(tmp_path):
    data = arrays(n=3500)
    writer = DemonstrationWriter(tmp_path / "c.h5", SCENE)
    committed = []
    for start in range(0, 3500, 10):
        writer.append_block({p: data[p][start:start + 10] for p, _ in STREAMS})
        committed.append(writer.samples_committed)
        # Never more than one second (1000 samples) recorded but not on disk.
        assert writer.samples_written - writer.samples_committed < 1000
    writer.close()
    assert committed[-1] == 3000


@pytest.mark.parametrize("mode, seed", [("block", 1), ("sample", 2)])
def test_recording_survives_sigkill(tmp_path, mode, seed):
    """A recorder writing at real-time pace is SIGKILLed at a time drawn from a fixed seed (which
    also seeds the data it writes); everything up to at most the last second before the kill is
    recovered, bit-identical to what it generated."""
    rng = np.random.default_rng(seed)
    kill_after = rng.uniform(1.3, 3.2)
    target = tmp_path / "killed.h5"
    path = tmp_path / "killed.partial.h5"  # where the writer records until a complete close
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, str(HERE / "demo_crash_writer.py"), str(target), str(seed), mode],
                            stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(kill_after)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        lines = proc.stdout.read().split("\n")
    finally:
        proc.kill()
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    assert not target.exists()  # an unfinished recording never takes the target's name
    reported = [line.split() for line in lines if line.strip()]
    n_reported, t_reported = int(reported[-1][0]), float(reported[-1][1])
    with pytest.warns(DemonstrationRecoveredWarning, match=r"recording was interrupted.*recovered (\d+) samples"):
        demo = Demonstration.load(path)
    info = f"seed {seed}, killed after {kill_after:.3f} s, last reported t = {t_reported}"
    assert demo.recovered is not None and demo.recovered.samples == demo.n_samples, info
    # At most the last second is lost, and nothing is invented.
    assert demo.t[-1] >= t_reported - 1.0, info
    assert demo.n_samples <= n_reported + crash_writer.BLOCK, info
    lost = t_reported - demo.t[-1]
    print(f"\ncrash test ({mode}): {info}; recovered {demo.n_samples} samples, lost {lost:.3f} s")
    generated = {p: [] for p, _ in STREAMS}
    count = 0
    for block in crash_writer.synthetic_blocks(seed, STREAMS):
        for p in generated:
            generated[p].append(block[p])
        count += crash_writer.BLOCK
        if count >= demo.n_samples:
            break
    for p, _ in STREAMS:
        expected = np.concatenate(generated[p])[: demo.n_samples]
        assert demo.stream(p).tobytes() == expected.tobytes(), (p, info)
    assert demo.scene == crash_writer.SCENE
    # The recovered demonstration saves as a complete file.
    demo.save(tmp_path / "repaired.h5")
    assert Demonstration.load(tmp_path / "repaired.h5").recovered is None


def _saved(tmp_path, n=500) -> Path:
    path = tmp_path / "d.h5"
    demo_from(arrays(n=n)).save(path)
    return path


@pytest.mark.parametrize("edit, message", [
    (lambda f: f.__delitem__("left/wrench"), "missing dataset 'left/wrench'"),
    (lambda f: (f.__delitem__("right/pose"), f.create_dataset("right/pose", data=np.zeros((500, 6)))),
     "dataset 'right/pose' has shape (500, 6), expected (500, 7) (T = 500 samples of 't')"),
    (lambda f: (f.__delitem__("base_pose"), f.create_dataset("base_pose", data=np.zeros((499, 7)))),
     "dataset 'base_pose' has shape (499, 7), expected (500, 7)"),
    (lambda f: f["t"].__setitem__(17, 0.0), "dataset 't' is not strictly increasing at sample 17: t[17] = 0.0 <= t[16] = 0.016"),
    (lambda f: f["left/wrench"].__setitem__((42, 3), np.nan),
     "dataset 'left/wrench' has a non-finite value at sample 42, column 3: nan"),
    (lambda f: f["right/grasp_point"].__setitem__(7, np.inf), "dataset 'right/grasp_point' has a non-finite value at sample 7: inf"),
    (lambda f: f.attrs.__delitem__("scene"), "missing root attribute 'scene'"),
    (lambda f: f.attrs.__setitem__("scene", "{not json"), "attribute 'scene' is not valid JSON"),
    (lambda f: f.attrs.__setitem__("schema_version", 3),
     "schema_version 3 is newer than this dlomimic"),
    (lambda f: f.attrs.__setitem__("schema_version", 0), "invalid schema_version 0, expected 1 to 2"),
])
def test_invalid_files_raise_errors_naming_the_dataset_and_sample(tmp_path, edit, message):
    path = _saved(tmp_path)
    with h5py.File(path, "r+") as f:
        edit(f)
    with pytest.raises(DemonstrationError, match=re.escape(message)) as info:
        Demonstration.load(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, dlomimic.Error) and isinstance(info.value, ValueError)


def test_invalid_arrays_raise_the_same_errors():
    data = arrays(n=100)
    data["left/pose"] = data["left/pose"][:, :6]
    with pytest.raises(DemonstrationError, match=re.escape("dataset 'left/pose' has shape (100, 6), expected (100, 7)")):
        demo_from(data)
    data = arrays(n=100)
    data["t"][50] = np.nan
    with pytest.raises(DemonstrationError, match=re.escape("dataset 't' has a non-finite value at sample 50: nan")):
        demo_from(data)


def test_truncated_file_is_a_clear_error(tmp_path):
    path = _saved(tmp_path, n=3000)
    data = path.read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DemonstrationError, match="truncated or corrupted"):
        Demonstration.load(cut)


def test_corrupted_data_is_detected_by_checksum(tmp_path):
    path = _saved(tmp_path, n=3000)
    with h5py.File(path, "r") as f:
        offset = f["left/pose"].id.get_chunk_info(0).byte_offset
    with open(path, "r+b") as fh:
        fh.seek(offset + 100)
        fh.write(b"\x13\x37" * 8)
    with pytest.raises(DemonstrationError, match=r"cannot read dataset 'left/pose' \(corrupted\?\)"):
        Demonstration.load(path)


def test_not_an_hdf5_file_and_missing_file(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"this is not HDF5" * 100)
    with pytest.raises(DemonstrationError, match="not a readable HDF5 demonstration file"):
        Demonstration.load(junk)
    with pytest.raises(DemonstrationError, match="no such file"):
        Demonstration.load(tmp_path / "missing.h5")


def test_writer_rejects_bad_samples(tmp_path):
    data = arrays(n=20)
    with DemonstrationWriter(tmp_path / "w.h5", SCENE) as writer:
        sample = {p: data[p][0] for p, _ in STREAMS}
        writer.append(sample)
        with pytest.raises(DemonstrationError, match=re.escape("dataset 't' is not strictly increasing at sample 1: 0.0 <= 0.0")):
            writer.append(sample)
        bad = {p: data[p][1] for p, _ in STREAMS}
        del bad["right/wrench"]
        with pytest.raises(DemonstrationError, match="sample is missing 'right/wrench'"):
            writer.append(bad)
        block = {p: data[p][2:10] for p, _ in STREAMS}
        block["left/pose"] = block["left/pose"][:, :3]
        with pytest.raises(DemonstrationError, match=re.escape("'left/pose' of the block has shape (8, 3), expected (8, 7)")):
            writer.append_block(block)
        block = {p: data[p][2:10] for p, _ in STREAMS}
        block["testbed_pose"] = block["testbed_pose"].copy()
        block["testbed_pose"][3, 2] = np.nan
        with pytest.raises(DemonstrationError, match=re.escape("dataset 'testbed_pose' has a non-finite value at sample 4, column 2")):
            writer.append_block(block)
        # A non-finite value in a per-sample append is found at the commit, with its sample index.
        bad = {p: data[p][1] for p, _ in STREAMS}
        bad["left/gripper"] = np.nan
        writer.append(bad)
        with pytest.raises(DemonstrationError, match=re.escape("dataset 'left/gripper' has a non-finite value at sample 1: nan")):
            writer.close()
    # The exception interrupted the recording: the file is not marked complete and keeps its
    # temporary name; the good sample before the bad one was committed.
    assert not (tmp_path / "w.h5").exists()
    with pytest.warns(DemonstrationRecoveredWarning, match="recovered 1 samples"):
        assert Demonstration.load(tmp_path / "w.partial.h5").n_samples == 1


# --- never overwrite, temporary name until complete ----------------------------------------------

def _record(path, n=1500, **kwargs):
    data = arrays(n=n)
    with DemonstrationWriter(path, SCENE, **kwargs) as writer:
        writer.append_block(data)
    return data


def test_writer_records_under_a_temporary_name_and_renames_when_complete(tmp_path):
    target = tmp_path / "demo.h5"
    data = arrays(n=1500)
    with DemonstrationWriter(target, SCENE) as writer:
        assert writer.partial_path == str(tmp_path / "demo.partial.h5")
        writer.append_block(data)
        assert not target.exists() and os.path.exists(writer.partial_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.h5"]
    assert Demonstration.load(target).t.tobytes() == data["t"].tobytes()


def test_writer_refuses_an_existing_file_unless_overwrite(tmp_path):
    target = tmp_path / "demo.h5"
    target.write_bytes(b"an earlier recording")
    with pytest.raises(DemonstrationError, match=re.escape(f"{target} exists; refusing to overwrite it")):
        DemonstrationWriter(target, SCENE)
    assert target.read_bytes() == b"an earlier recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.h5"]  # no temporary file left either
    data = _record(target, overwrite=True)
    assert Demonstration.load(target).stream("left/pose").tobytes() == data["left/pose"].tobytes()
    _record(tmp_path / "new" / "folder" / "demo.h5")  # missing folders are created, like mkdir -p
    assert Demonstration.load(tmp_path / "new" / "folder" / "demo.h5").n_samples == 1500
    with pytest.raises(DemonstrationError, match=re.escape(f"cannot create its folder, {target} is a file")):
        DemonstrationWriter(target / "inside" / "demo.h5", SCENE)


def test_interrupted_recording_keeps_its_temporary_name_and_the_target(tmp_path):
    target = tmp_path / "demo.h5"
    target.write_bytes(b"an earlier recording")
    data = arrays(n=2500)
    with pytest.raises(KeyboardInterrupt):
        with DemonstrationWriter(target, SCENE, overwrite=True) as writer:
            writer.append_block({p: a[:2500] for p, a in data.items()})
            raise KeyboardInterrupt
    assert target.read_bytes() == b"an earlier recording"
    with pytest.warns(DemonstrationRecoveredWarning, match="recording was interrupted"):
        demo = Demonstration.load(tmp_path / "demo.partial.h5")
    assert demo.n_samples == 2500 and demo.t.tobytes() == data["t"].tobytes()
    # A second interrupted recording never replaces the first one's temporary file.
    with DemonstrationWriter(target, SCENE, overwrite=True) as second:
        assert second.partial_path == str(tmp_path / "demo.partial.1.h5")
        second.append_block({p: a[:10] for p, a in data.items()})
    with pytest.warns(DemonstrationRecoveredWarning):
        assert Demonstration.load(tmp_path / "demo.partial.h5").n_samples == 2500
    assert Demonstration.load(target).n_samples == 10


def test_close_unfinished_recordings_names_the_temporary_files(tmp_path):
    from dlomimic.recording import close_unfinished_recordings

    close_unfinished_recordings()  # forget other tests' writers
    data = arrays(n=1200)
    open_writer = DemonstrationWriter(tmp_path / "open.h5", SCENE)
    open_writer.append_block({p: a[:1200] for p, a in data.items()})  # 1000 committed, 200 buffered
    finished = DemonstrationWriter(tmp_path / "finished.h5", SCENE)
    finished.close()
    assert close_unfinished_recordings() == [str(tmp_path / "open.partial.h5")]
    assert open_writer.closed
    with pytest.warns(DemonstrationRecoveredWarning):
        assert Demonstration.load(tmp_path / "open.partial.h5").n_samples == 1200  # the buffer was committed
    assert close_unfinished_recordings() == []


# --- every unreadable file is a DemonstrationError ----------------------------------------------

def test_metadata_damage_is_a_demonstration_error(tmp_path):
    path = _saved(tmp_path, n=3000)
    data = bytearray(path.read_bytes())
    data[2000:4000] = bytes(2000)
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes(bytes(data))
    with pytest.raises(DemonstrationError) as info:
        Demonstration.load(damaged)
    assert str(info.value).startswith(f"{damaged}: ")


def test_random_overwrites_raise_demonstration_error_or_load_the_same_data(tmp_path):
    """256 random bytes written at a random offset (seeded): either the damage is detected
    (DemonstrationError, never another exception) or it did not touch what load() returns."""
    path = _saved(tmp_path, n=3000)
    original = Demonstration.load(path)
    clean = path.read_bytes()
    rng = np.random.default_rng(16)
    outcomes = {"error": 0, "same": 0}
    for trial in range(60):
        data = bytearray(clean)
        offset = int(rng.integers(0, len(data) - 256))
        data[offset:offset + 256] = rng.integers(0, 256, 256, dtype=np.uint8).tobytes()
        damaged = tmp_path / f"damaged{trial}.h5"
        damaged.write_bytes(bytes(data))
        try:
            demo = Demonstration.load(damaged)
        except DemonstrationError as error:
            assert str(error).startswith(f"{damaged}: "), error
            outcomes["error"] += 1
            continue
        for p, _ in STREAMS:
            assert demo.stream(p).tobytes() == original.stream(p).tobytes(), (trial, offset, p)
        assert demo.scene_json == original.scene_json
        outcomes["same"] += 1
    print(f"\n60 random 256-byte overwrites: {outcomes}")
    assert outcomes["error"] > 0


def _unfinished(tmp_path, n=3000) -> Path:
    """An unfinished recording (no `complete` attribute) of n samples."""
    path = _saved(tmp_path, n=n)
    with h5py.File(path, "r+") as f:
        del f.attrs["complete"]
    return path


def test_nan_in_t_before_the_last_committed_sample_is_corruption(tmp_path):
    path = _unfinished(tmp_path)
    with h5py.File(path, "r+") as f:
        f["t"][1234] = np.nan
    message = (f"{path}: dataset 't' has a non-finite value at sample 1234 (nan) before its last committed "
               "sample 2999: the file is corrupted, not an interrupted recording; "
               "Demonstration.load(path, recover=True) keeps the 1234 samples before it")
    with pytest.raises(DemonstrationError, match=re.escape(message)):
        Demonstration.load(path)
    with pytest.warns(DemonstrationRecoveredWarning, match=r"recovered 1234 samples .*cut at the damage"):
        demo = Demonstration.load(path, recover=True)
    assert demo.n_samples == 1234
    assert demo.t.tobytes() == (np.arange(1234) / 1000.0).tobytes()
    assert demo.recovered.corruption.startswith("dataset 't' has a non-finite value at sample 1234")


def test_a_nan_tail_is_an_interruption(tmp_path):
    path = _unfinished(tmp_path)
    with h5py.File(path, "r+") as f:
        f["t"][2500:] = np.nan  # the last commit's t never reached the disk
    with pytest.warns(DemonstrationRecoveredWarning, match="recovered 2500 samples"):
        demo = Demonstration.load(path)
    assert demo.n_samples == 2500 and demo.recovered.corruption == ""


def test_a_step_back_in_t_is_corruption_and_recover_keeps_the_prefix(tmp_path):
    path = _unfinished(tmp_path)
    with h5py.File(path, "r+") as f:
        f["t"][2000] = 0.5
    with pytest.raises(DemonstrationError, match=re.escape("dataset 't' is not strictly increasing at sample 2000")):
        Demonstration.load(path)
    with pytest.warns(DemonstrationRecoveredWarning, match="recovered 2000 samples"):
        demo = Demonstration.load(path, recover=True)
    assert demo.n_samples == 2000 and demo.t[-1] == 1.999


def test_recover_of_a_complete_file_with_a_nan_keeps_the_prefix(tmp_path):
    path = _saved(tmp_path, n=3000)
    with h5py.File(path, "r+") as f:
        f["left/wrench"][1700, 2] = np.nan
    with pytest.raises(DemonstrationError, match="dataset 'left/wrench' has a non-finite value at sample 1700"):
        Demonstration.load(path)
    with pytest.warns(DemonstrationRecoveredWarning, match=r"the file is damaged; recovered 1700 samples"):
        assert Demonstration.load(path, recover=True).n_samples == 1700


def test_streams_are_the_cpp_recorders_table_with_t_last():
    """STREAMS is derived from dlomimic._core.recording_streams() (robot/recorded_streams.hpp); the
    expectation is the schema of docs/demonstration_format.md, written out."""
    from dlomimic._core import recording_streams

    arm = [("pose", 7), ("wrench", 6), ("gripper", None), ("gripper_command", None), ("grasp_point", None),
           ("joint_positions", 7)]
    expected = [(f"{side}/{name}", cols) for side in ("left", "right") for name, cols in arm]
    expected += [("base_pose", 7), ("testbed_pose", 7), ("t", None)]
    assert STREAMS == tuple(expected)
    table = recording_streams()
    assert [(name, cols) for name, cols, _ in table] == [("t", None)] + expected[:-1]
    assert dict((name, unit) for name, _, unit in table)["left/wrench"] == "N, Nm"
    assert [name for name, _, _ in recording_streams(execution=True)] == [name for name, _, _ in table] + ["step"]


def _sim_state(k=30, nq=9, seed=2):
    rng = np.random.default_rng(seed)
    return 0.04 * np.arange(k), rng.standard_normal((k, nq)), rng.standard_normal((k, 3))


def test_writer_records_the_simulator_state_and_save_keeps_it(tmp_path):
    data = arrays(n=1500, seed=4)
    t, qpos, offset = _sim_state()
    path = tmp_path / "state.h5"
    with DemonstrationWriter(path, SCENE, sim_state_nq=9, sim_state_rate_hz=25.0) as writer:
        writer.append_block({p: data[p] for p, _ in STREAMS})
        for start in (0, 1, 17):  # blocks of 1, 16 and 13 samples
            stop = {0: 1, 1: 17, 17: 30}[start]
            writer.append_sim_state(t[start:stop], qpos[start:stop], offset[start:stop])
    demo = Demonstration.load(path)
    assert demo.schema_version == SCHEMA_VERSION == 2
    s = demo.sim_state
    assert s.rate_hz == 25.0 and s.nq == 9 and s.qpos.dtype == np.float32
    assert s.t.tobytes() == t.tobytes() and s.base_offset.tobytes() == offset.tobytes()
    assert s.qpos.tobytes() == qpos.astype(np.float32).tobytes()  # stored as float32 (0.1 um at 1 m)
    copy = tmp_path / "copy.h5"
    demo.save(copy)
    with h5py.File(path) as a, h5py.File(copy) as b:
        assert walk(a)["sim_state/qpos"] == walk(b)["sim_state/qpos"]
        assert walk(a)["sim_state/t"] == walk(b)["sim_state/t"]
    assert Demonstration.load(copy).sim_state.qpos.tobytes() == s.qpos.tobytes()


def test_a_file_without_simulator_state_loads_with_none(tmp_path):
    """Schema 1 files (and recordings of a real robot) have no sim_state/ group."""
    path = _saved(tmp_path)
    with h5py.File(path, "r+") as f:
        f.attrs["schema_version"] = np.int64(1)
    demo = Demonstration.load(path)
    assert demo.schema_version == 1 and demo.sim_state is None


def test_writer_rejects_bad_simulator_state(tmp_path):
    t, qpos, offset = _sim_state(k=4)
    with DemonstrationWriter(tmp_path / "a.h5", SCENE) as writer:
        with pytest.raises(DemonstrationError, match="this writer has no sim_state datasets"):
            writer.append_sim_state(t, qpos, offset)
    with pytest.raises(DemonstrationError, match=re.escape("sim_state_rate_hz must be finite and > 0 Hz, got None")):
        DemonstrationWriter(tmp_path / "b.h5", SCENE, sim_state_nq=9)
    assert not list(tmp_path.glob("b*"))  # refused before any file was opened
    with DemonstrationWriter(tmp_path / "c.h5", SCENE, sim_state_nq=9, sim_state_rate_hz=25.0) as writer:
        with pytest.raises(DemonstrationError, match=re.escape("sim_state/qpos of samples 0.. has shape (4, 8), expected (4, 9)")):
            writer.append_sim_state(t, qpos[:, :8], offset)
        writer.append_sim_state(t, qpos, offset)
        with pytest.raises(DemonstrationError, match="dataset 'sim_state/t' is not strictly increasing at sample 4"):
            writer.append_sim_state(t, qpos, offset)
        bad = qpos.copy()
        bad[2, 3] = np.inf
        with pytest.raises(DemonstrationError, match=re.escape("dataset 'sim_state/qpos' has a non-finite value at sample 6, column 3: inf")):
            writer.append_sim_state(t + 1.0, bad, offset)
