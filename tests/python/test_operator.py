"""The virtual operator's demonstration (the session's `demo_path` fixture): success, duration,
paper grasp order, contact during insertions, file loading, open-loop replay."""
import json

import numpy as np
import pytest

import dlomimic
from dlomimic.simulation.replay import replay_demonstration
from dlomimic.simulation.operator import OperatorParams, demo_scene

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


def test_each_manipulate_inserts_into_its_own_constraint(demo_recording, demo_path):
    """Issue 14 on the default (offset) layout: constraint 1 first holds the tube during the first
    Manipulate and never lets it go again; constraint 2 first holds it during the second Manipulate
    and, from the end of that Manipulate's insertion on, holds it to the end (the operator may push
    it in again within the Manipulate if it springs out: seed 0 does)."""
    from dlomimic.execution.insertions import insertions
    from dlomimic.plan import extract_plan

    demo = dlomimic.Demonstration.load(demo_path)
    assert [(c["x"], c["y"]) for c in demo.scene["constraints"]] == [(0.0, -0.25), (-0.10, 0.25)]
    events = json.loads(demo.sim.attrs["constraint_events"])
    assert events == demo_recording.constraint_events
    assert events[0] == {"t": 0.0, "constraint_1": False, "constraint_2": False}
    # The Manipulate windows from the recorded grasp points (plan extraction), not from the operator.
    plan = extract_plan(demo)
    manipulates = [s for s in plan.segments if "M" in (s.left, s.right)]
    assert [(s.left, s.right) for s in manipulates] == [("I", "M"), ("I", "M")]
    first, second = insertions(events)
    print(f"\nManipulates {[(round(s.start, 2), round(s.end, 2)) for s in manipulates]}; "
          f"constraint 1 first at {first.first_time_s} s, constraint 2 at {second.first_time_s} s")
    period = 0.25  # the operator samples constraint_status() every 0.25 s
    m1, m2 = manipulates
    assert first.first_time_s is not None and m1.start <= first.first_time_s <= m1.end + period
    assert second.first_time_s is not None and m2.start <= second.first_time_s <= m2.end + period
    assert not first.lost
    c2_changes = [e for prev, e in zip(events, events[1:]) if e["constraint_2"] != prev["constraint_2"]]
    assert c2_changes[-1]["constraint_2"] and m2.start <= c2_changes[-1]["t"] <= m2.end + period
    assert events[-1]["constraint_1"] and events[-1]["constraint_2"]
    # At the end of the first Manipulate the tube lies in constraint 1 only.
    status_after_m1 = [e for e in events if e["t"] <= m1.end + period][-1]
    assert (status_after_m1["constraint_1"], status_after_m1["constraint_2"]) == (True, False)


def numpy_constraint_status(centerline, scene):
    """The README's constraint criterion, re-implemented: the centerline (N, 3), world frame, crosses
    constraint i's mid cross-section strictly between its walls and below the wall tops."""
    status = []
    for c in scene["constraints"]:
        cos, sin = np.cos(c["yaw"]), np.sin(c["yaw"])
        d = centerline - [c["x"], c["y"], scene["table_height"]]
        local = np.column_stack([cos * d[:, 0] + sin * d[:, 1], -sin * d[:, 0] + cos * d[:, 1], d[:, 2]])
        inside = False
        for p0, p1 in zip(local[:-1], local[1:]):
            if (p0[1] > 0) != (p1[1] > 0):
                p = p0 + p0[1] / (p0[1] - p1[1]) * (p1 - p0)
                if abs(p[0]) < scene["wall_gap"] / 2 and 0 < p[2] < scene["wall_height"]:
                    inside = True
                    break
        status.append(inside)
    return status


def test_recorded_constraint_events_match_the_recorded_tube(demo_path):
    demo = dlomimic.Demonstration.load(demo_path)
    events = json.loads(demo.sim.attrs["constraint_events"])
    times = np.array([e["t"] for e in events])
    # Ground truth every 0.25 s on the recording's clock, from start to end.
    assert demo.sim.t[0] <= 0.25 + 1e-9 and demo.sim.t[-1] == pytest.approx(demo.t[-1], abs=1e-9)
    assert np.diff(demo.sim.t).max() <= 0.25 + 1e-9
    for t, centerline in zip(demo.sim.t, demo.sim.tube_centerline):
        event = events[int(np.searchsorted(times, t, side="right")) - 1]
        assert numpy_constraint_status(centerline, demo.scene) == [event["constraint_1"], event["constraint_2"]], t
    # The final configuration bends the tube: where it crosses the two mid-planes it is 0.10 m apart
    # across its direction (c2's offset), within the 5 mm clearance either side of each gap.
    final = demo.sim.tube_centerline[-1]
    crossing_x = [np.interp(c["y"], final[:, 1], final[:, 0]) for c in demo.scene["constraints"]]
    assert crossing_x[0] - crossing_x[1] == pytest.approx(0.10, abs=0.011)


def test_operator_refuses_turned_constraints():
    from dlomimic.simulation import simulator as sim
    from dlomimic.simulation.operator import VirtualOperator

    scene = demo_scene()
    scene.constraints = [sim.ConstraintPlacement(0.0, -0.25, 0.0), sim.ConstraintPlacement(-0.10, 0.25, 0.3)]
    simulator = sim.Simulator(scene)
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^the virtual operator inserts into constraints whose walls run along the robot's "
                             r"y axis \(\|yaw\| <= 0.05 rad\); constraint 2 has yaw 0.300 rad$"):
        VirtualOperator(simulator, sim.TeleopSession(simulator))


def test_demo_scene_layouts():
    offset, inline = demo_scene(), demo_scene(layout="inline")
    assert [(c.x, c.y) for c in offset.constraints] == [(0.0, -0.25), (-0.10, 0.25)]
    assert [(c.x, c.y) for c in inline.constraints] == [(0.0, -0.25), (0.0, 0.25)]
    assert [m.arc_length for m in offset.markers] == [m.arc_length for m in inline.markers]


def test_demo_scene_puts_markers_at_the_grasp_arc_lengths():
    p = OperatorParams()
    arcs = sorted(m.arc_length for m in demo_scene(p).markers)
    assert arcs == sorted({p.s_left, p.s_right_1, p.s_right_2, p.s_right_3})


def test_replay_runs_open_loop(demo_recording):
    # The first 15 s (left grasp and carry, right grasp): the full replay takes as long as the
    # recording; `dlomimic replay demo.h5` does all of it.
    report = replay_demonstration(demo_recording.path, seconds=15.0)
    print("\nreplay:", json.dumps(report))
    # No safety stop or physics error: the replay ran the whole 15 s.
    assert report["fault"] == ""
    assert report["duration"] == pytest.approx(15.0, abs=1e-3)
    # Open loop in the same scene from the same start: the arms follow the recording. The
    # commands are the recorded MEASURED poses, which the Cartesian controller (tracking gain
    # 8 /s) follows with a lag of about v / 8 s: at the operator's peak hand speed (1.875 x
    # 0.17 m/s = 0.32 m/s) up to 4 cm, on average a few millimetres.
    for arm in ("left", "right"):
        d = report["deviation"][arm]
        assert d["max"] >= d["mean"] >= 0.0
        assert d["mean"] < 0.01
        assert d["max"] < 0.32 / 8.0
    # The task status at the end is the recording's at the same time (its last change before 15 s).
    recorded = [e for e in demo_recording.constraint_events if e["t"] <= 15.0][-1]
    assert report["constraints"] == [recorded["constraint_1"], recorded["constraint_2"]]


def test_different_seeds_give_slightly_different_motions():
    from dlomimic.simulation import simulator as sim
    from dlomimic.simulation.operator import VirtualOperator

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


def test_the_grasp_orientation_is_the_so3_rotation_of_the_grasp_matrix():
    """The operator keeps its recorded arithmetic (operator._grasp_matrix_quaternion); it must be
    the same rotation as dlomimic.so3.from_matrix gives, with x along the tube and z down."""
    from dlomimic import so3
    from dlomimic.simulation.operator import grasp_quaternion

    rng = np.random.default_rng(3)
    for angle in np.r_[rng.uniform(-np.pi, np.pi, 200), 0.0, np.pi / 2, np.pi]:
        tangent = np.array([np.cos(angle), np.sin(angle), rng.normal(0.0, 0.1)])
        q = grasp_quaternion(tangent)
        n = np.array([tangent[0], tangent[1], 0.0]) / np.hypot(tangent[0], tangent[1])
        n = -n if n[1] < 0 else n
        expected = so3.from_matrix(np.column_stack([n, np.cross([0.0, 0.0, -1.0], n), [0.0, 0.0, -1.0]]))
        assert abs(abs(float(np.dot(q, expected))) - 1.0) < 1e-14
        R = so3.to_matrix(q)
        assert np.allclose(R[:, 0], n, atol=1e-15) and np.allclose(R[:, 2], [0.0, 0.0, -1.0], atol=1e-15)
