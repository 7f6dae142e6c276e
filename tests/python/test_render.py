"""dlomimic.simulation.render and `dlomimic render`: the recorded simulator state (sim_state/) of a short
execution, stills checked against the tube's projected centreline, clips' frame counts, and the
one-line errors."""
from __future__ import annotations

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
from dlomimic import RunReason
from dlomimic.simulation import simulator as sim
from dlomimic.perception import OracleLocator
from dlomimic.simulation.render import NoSimStateError, RecordingRenderer, render_clip, render_frame
from dlomimic.recording.state import STATE_RATE_HZ

DLOMIMIC = [sys.executable, "-m", "dlomimic.cli"]


def dlomimic_cli(*args, timeout=300):
    return subprocess.run([*DLOMIMIC, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def error_line(process) -> str:
    lines = process.stderr.splitlines()
    assert process.returncode == 2 and len(lines) == 1, process.stderr
    return lines[0]


@pytest.fixture(scope="module")
def lift(tmp_path_factory) -> Path:
    """A recorded execution of sim.grasp_and_lift_plan (the left hand lifts the tube by about 7 cm)."""
    path = tmp_path_factory.mktemp("render") / "lift.h5"
    simulator = sim.Simulator(sim.SceneParams())
    plan = sim.grasp_and_lift_plan(simulator, lift=0.15, duration=2.0)
    result = dlomimic.run_plan(plan, sim.SimRobot(simulator), OracleLocator(simulator),
                               options=dlomimic.SessionOptions(record=path), judge=simulator.constraint_status,
                               scene=json.dumps(simulator.params.to_dict(), sort_keys=True))
    assert result.reason == RunReason.done, result
    assert simulator.state_log_rate_hz is None  # run_plan stopped the log
    return path


def _centerlines(demo) -> np.ndarray:
    """(K, N+1, 3) world tube centreline of every recorded state, by a simulator of its own."""
    simulator = sim.Simulator(sim.SceneParams.from_dict(demo.scene))
    out = []
    for q in demo.sim_state.qpos:
        simulator.set_qpos(q.astype(np.float64))
        out.append(simulator.tube_centerline("world"))
    return np.asarray(out)


def _project(frame, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) pixels [u v] and (n,) optical-axis depths [m] of world points through the frame's
    pinhole camera (NumPy)."""
    p = (points - np.asarray(frame.camera_position)) @ np.asarray(frame.camera_rotation)  # camera frame
    k = frame.intrinsics
    return np.column_stack([k.cx + k.fx * p[:, 0] / -p[:, 2], k.cy - k.fy * p[:, 1] / -p[:, 2]]), -p[:, 2]


def _tube_coloured(rgb: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Per pixel: the tube's hue (rgba 0.85 0.85 0.8: red = green, blue a little lower), lit,
    shadowed or saturated white; not the floor's bluish grey, the walls' neutral grey, the brown
    table or the orange arms."""
    px = rgb[np.round(uv[:, 1]).astype(int), np.round(uv[:, 0]).astype(int)].astype(int)
    r, g, b = px[:, 0], px[:, 1], px[:, 2]
    tinted = (b <= r - 3) & (b >= 0.85 * r) & (r >= 40)
    return (np.abs(r - g) <= 6) & (tinted | (px.min(axis=1) >= 245))


def _unmarked(scene: dict, nodes: int) -> np.ndarray:
    """(nodes,) True for the centreline nodes away from the coloured marker rings."""
    params = sim.SceneParams.from_dict(scene)
    s = np.linspace(0.0, params.tube_length, nodes)
    near = [np.abs(s - m.arc_length) <= 0.5 * params.marker_width + 0.01 for m in params.markers]
    return ~np.any(near, axis=0)


def test_execution_records_the_state_at_25_hz_consistent_with_the_1khz_joints(lift):
    demo = dlomimic.Demonstration.load(lift)
    state = demo.sim_state
    assert state.rate_hz == STATE_RATE_HZ == 25.0
    np.testing.assert_allclose(np.diff(state.t), 0.04, atol=1e-9)
    assert state.t[0] <= demo.t[0] and demo.t[-1] - state.t[-1] < 0.04
    # The recorded qpos puts the arms where the 1 kHz stream says they were at that time.
    simulator = sim.Simulator(sim.SceneParams.from_dict(demo.scene))
    for k in range(1, len(state.t), 37):
        i = int(np.argmin(np.abs(demo.t - state.t[k])))
        assert abs(demo.t[i] - state.t[k]) < 1e-9
        simulator.set_qpos(state.qpos[k].astype(np.float64))
        for arm in ("left", "right"):
            np.testing.assert_allclose(simulator.joint_positions(arm), demo.arm(arm).joint_positions[i], atol=2e-6)


def test_still_shows_the_tube_where_the_recorded_state_puts_it(lift):
    demo = dlomimic.Demonstration.load(lift)
    lines = _centerlines(demo)
    k0, k1 = 0, int(np.argmax(lines[:, :, 2].max(axis=1)))  # at rest / lifted highest
    assert lines[k1, :, 2].max() - lines[k0, :, 2].max() > 0.04
    unmarked = _unmarked(demo.scene, lines.shape[1])
    for camera in ("head", "free"):
        renderer = RecordingRenderer(lift, camera)
        images, pixels = [], []
        for k in (k0, k1):
            images.append(renderer.frame(float(demo.sim_state.t[k]), caption=False))
            frame = renderer.renderer.render(renderer.simulator, renderer.camera)
            uv, depth = _project(frame, lines[k])
            h, w = images[-1].shape[:2]
            inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h) & unmarked
            pixels.append(np.where(inside[:, None], uv, np.nan))
            uv, depth = uv[inside], depth[inside]
            rendered = np.asarray(frame.depth)[np.round(uv[:, 1]).astype(int), np.round(uv[:, 0]).astype(int)]
            # Where nothing (an arm, a gripper) is in front of the node, the pixel is the tube's
            # surface, at the node's depth less at most a radius, and tube-coloured.
            visible = rendered > depth - 0.03
            assert visible.sum() >= 10, camera
            assert (np.abs(rendered[visible] - depth[visible]) < 0.03).mean() >= 0.9, camera
            assert _tube_coloured(images[-1], uv[visible]).mean() >= 0.9, camera
        if camera == "free":  # the head camera looks down on the lift: it moves by 5 px at most
            # Where the tube moved by more than 8 px, the lifted image is tube-coloured at the new
            # position and the image at rest was not (the table or the floor there).
            moved = np.linalg.norm(pixels[1] - pixels[0], axis=1) > 8
            uv = pixels[1][moved]
            assert len(uv) >= 5
            now, before = _tube_coloured(images[1], uv), _tube_coloured(images[0], uv)
            assert now.mean() >= 0.7 and (now & ~before).mean() >= 0.5


def test_cli_still_is_the_library_frame_with_its_caption(lift, tmp_path):
    import cv2

    out = tmp_path / "still.png"
    process = dlomimic_cli("render", lift, "--frame", 2.5, "--out", out, "--camera", "free")
    assert process.returncode == 0, process.stderr
    assert process.stdout.strip() == f"still at t = 2.500 s (free camera): {out}"
    written = cv2.imread(str(out))[:, :, ::-1]
    expected = render_frame(lift, 2.5, camera="free")
    assert np.array_equal(written, expected)
    plain = render_frame(lift, 2.5, camera="free", caption=False)
    assert not np.array_equal(plain[-12:], expected[-12:]) and np.array_equal(plain[:400], expected[:400])
    assert re.fullmatch(r"t =\s+2\.50 s   [GSMI]_l [GSMI]_r   c1 no  c2 no", RecordingRenderer(lift).caption(2.5))


def test_clip_has_the_expected_frame_count(lift, tmp_path):
    import cv2

    out = tmp_path / "clip.mp4"
    process = dlomimic_cli("render", lift, "--out", out, "--start", 1, "--end", 3, "--fps", 10,
                           "--width", 320, "--height", 240)
    assert process.returncode == 0, process.stderr
    assert process.stdout.startswith("21 frames at 10 fps, t = 1.000 to 3.000 s, 320x240 (head camera)")
    capture = cv2.VideoCapture(str(out))
    frames = 0
    while True:
        ok, image = capture.read()
        if not ok:
            break
        assert image.shape == (240, 320, 3)
        frames += 1
    capture.release()
    assert frames == 21 == math.floor((3 - 1) * 10) + 1
    # A larger image than the scene's camera (the render rebuilds the offscreen buffer).
    clip = render_clip(lift, tmp_path / "big.mp4", start=2.0, end=2.2, width=800, height=600)
    assert (clip.frames, clip.width, clip.height) == (int(0.2 * STATE_RATE_HZ + 1e-9) + 1, 800, 600)


def test_errors_are_typed_and_one_line(lift, tmp_path):
    old = tmp_path / "old.h5"
    shutil.copy(lift, old)
    with h5py.File(old, "r+") as f:
        del f["sim_state"]
        f.attrs["schema_version"] = np.int64(1)
    with pytest.raises(NoSimStateError, match="the recording has no simulator state"):
        render_frame(old, 1.0)
    assert error_line(dlomimic_cli("render", old, "--frame", 1, "--out", tmp_path / "x.png")) == (
        f"dlomimic render: {old}: the recording has no simulator state (sim_state/, schema_version 2), so it "
        f"cannot be rendered; record it again with this dlomimic (dlomimic demo record, dlomimic execute --record)")
    end = RecordingRenderer(lift).end
    assert error_line(dlomimic_cli("render", lift, "--frame", 99, "--out", tmp_path / "x.png")) == (
        f"dlomimic render: render: t = 99.000 s is outside the recording (0.000 to {end:.3f} s)")
    with pytest.raises(dlomimic.ParameterError, match=re.escape("render: end = 100.000 s is outside the recording")):
        render_clip(lift, tmp_path / "c.mp4", start=1.0, end=100.0)
    with pytest.raises(dlomimic.ParameterError,
                       match=re.escape("render: unknown camera 'side'; valid cameras: 'head', 'free'")):
        render_frame(lift, 1.0, camera="side")
    assert error_line(dlomimic_cli("render", lift, "--frame", 1, "--out", tmp_path / "x.png", "--camera", "side")) == (
        "dlomimic render: render: unknown camera 'side'; valid cameras: 'head', 'free'")
    missing = tmp_path / "no" / "such" / "clip.mp4"
    line = error_line(dlomimic_cli("render", lift, "--out", missing))
    assert line.startswith(f"dlomimic render: {missing}: No such file or directory") and not missing.parent.exists()
    assert error_line(dlomimic_cli("render", lift, "--out", tmp_path / "clip.avi")) == (
        f"dlomimic render: render: clip output '{tmp_path / 'clip.avi'}' must end with .mp4")
    assert not os.path.exists(tmp_path / "x.png")


def test_a_recorded_demonstration_has_its_state_and_renders(demo_path):
    demo = dlomimic.Demonstration.load(demo_path)
    state = demo.sim_state
    assert state is not None and state.nq == sim.Simulator(sim.SceneParams.from_dict(demo.scene)).nq
    assert abs(len(state.t) - (demo.t[-1] - state.t[0]) * STATE_RATE_HZ) <= 1.5
    renderer = RecordingRenderer(demo_path, "free")
    t = 0.5 * (demo.t[0] + demo.t[-1])
    assert renderer.frame(t).shape == (renderer.height, renderer.width, 3)
    segment = next(s for s in dlomimic.extract_plan(demo).segments if s.start <= t <= s.end)
    assert f"{segment.left}_l {segment.right}_r" in renderer.caption(t)
