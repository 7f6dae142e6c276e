"""The virtual operator's demonstration (the session's `demo_path` fixture): success, duration,
paper grasp order, contact during insertions, file loading, open-loop replay."""
import json

import numpy as np
import pytest

import dlomimic
from dlomimic.demo_cli import replay_demonstration
from dlomimic.operator import OperatorParams, demo_scene

PAPER_ORDER = [("left", "grasp"), ("right", "grasp"), ("left", "release"), ("right", "release"),
               ("right", "grasp"), ("left", "grasp"), ("right", "release"), ("right", "grasp"),
               ("left", "release"), ("right", "release")]


def test_demonstration_succeeds_in_time_and_loads(demo_recording, demo_path):
    r = demo_recording
    print(f"\ndemonstration {r.duration:.1f} s recorded in {r.wall_time:.1f} s wall, "
          f"{r.file_size / 1e6:.1f} MB = {r.file_size / 1e6 / (r.duration / 60):.1f} MB/min")
    assert r.constraints == [True, True]
    assert 60.0 <= r.duration <= 150.0
    demo = dlomimic.Demonstration.load(demo_path)
    assert demo.n_samples == r.samples
    assert demo.duration == pytest.approx(r.duration, abs=2e-3)
    assert demo.sim.attrs["constraint_1"] and demo.sim.attrs["constraint_2"]
    # The scene's markers sit where the operator grasped (it is recorded in the file).
    markers = sorted(m["arc_length"] for m in demo.scene["markers"])
    for e in r.events:
        if e.kind == "grasp":
            assert min(abs(e.arc_length - m) for m in markers) < 0.015, e


def test_grasp_events_follow_the_paper_and_one_arm_at_a_time(demo_path):
    demo = dlomimic.Demonstration.load(demo_path)
    # Events from the recorded gripper commands (independent of the operator's own log).
    events = []
    for arm in ("left", "right"):
        closed = demo.arm(arm).gripper_command > 0
        for k in np.nonzero(np.diff(closed.astype(int)))[0]:
            events.append((demo.t[k + 1], arm, "grasp" if closed[k + 1] else "release"))
    events.sort()
    assert [(a, k) for _, a, k in events] == PAPER_ORDER
    # Every grasp holds the tube (the fingers' contacts give a grasp point).
    for t, arm, kind in events:
        if kind == "grasp":
            i = np.searchsorted(demo.t, t + 0.6)
            assert demo.arm(arm).grasp_point[i] > 0.0, (arm, t)


def test_insertions_show_contact_force(demo_path):
    demo = dlomimic.Demonstration.load(demo_path)
    closed = {a: demo.arm(a).gripper_command > 0 for a in ("left", "right")}
    # Insertion windows: the left has just released and the right holds the tube alone (the two
    # manipulations; the right's lone grasp in between starts with its own grasp instead).
    alone = closed["right"] & ~closed["left"]
    edges = np.flatnonzero(np.diff(alone.astype(int)))
    windows = [(edges[i] + 1, edges[i + 1] + 1) for i in range(0, len(edges) - 1, 2)
               if closed["left"][edges[i]]]
    assert len(windows) == 2
    fz = demo.right.wrench[:, 2]
    for a, b in windows:
        # Free carrying: the tube's weight pulls down (fz < 0); pushing the tube onto the walls
        # makes the upward contact force rise well above that (at least 5 N, measured ~10-30 N).
        baseline = np.median(fz[a:a + 500])
        assert fz[a:b].max() - baseline > 5.0, (demo.t[a], demo.t[b])


def test_demo_scene_puts_markers_at_the_grasp_arc_lengths():
    p = OperatorParams()
    arcs = sorted(m.arc_length for m in demo_scene(p).markers)
    assert arcs == sorted({p.s_left, p.s_right_1, p.s_right_2, p.s_right_3})


def test_replay_runs_open_loop(demo_path):
    # The first 15 s (left grasp and carry, right grasp): the full replay takes as long as the
    # recording; `dlomimic replay demo.h5` does all of it.
    report = replay_demonstration(demo_path, seconds=15.0)
    print("\nreplay:", json.dumps(report))
    demo = dlomimic.Demonstration.load(demo_path)
    assert report["duration"] > 0
    for arm in ("left", "right"):
        d = report["deviation"][arm]
        assert np.isfinite(d["mean"]) and d["max"] >= d["mean"] >= 0.0
    if not report["fault"]:
        assert report["duration"] == pytest.approx(15.0, abs=1e-3)
        # Open loop in the same scene from the same start: the arms follow the recording. The
        # commands are the recorded MEASURED poses, which the Cartesian controller (tracking gain
        # 8 /s) follows with a lag of about v / 8 s: at the operator's peak hand speed (1.875 x
        # 0.17 m/s = 0.32 m/s) up to 4 cm, on average a few millimetres.
        for arm in ("left", "right"):
            assert report["deviation"][arm]["mean"] < 0.01
            assert report["deviation"][arm]["max"] < 0.32 / 8.0


def test_different_seeds_give_slightly_different_motions():
    from dlomimic import sim
    from dlomimic.operator import VirtualOperator

    ends, durations = [], []
    for seed in (0, 1):
        simulator = sim.Simulator(demo_scene())
        session = sim.TeleopSession(simulator)
        op = VirtualOperator(simulator, session, OperatorParams(seed=seed))
        start = np.asarray(session.pose("left"))[:3]
        op.move("left", start + [0.05, 0.0, 0.0], settle=0.0)
        ends.append(np.asarray(session.intended_pose("left"))[:3])
        durations.append(session.time)
    # Waypoint variation: a few millimetres (std 4 mm per axis); timing: a few per cent.
    d = np.linalg.norm(ends[0] - ends[1])
    assert 1e-4 < d < 0.03
    assert durations[0] != durations[1]
