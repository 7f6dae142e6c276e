"""dlomimic.core.segment: the plan extraction's segmentation rule (docs/plan_extraction.md)."""
from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import dlomimic

# The combined state machine as documented in docs/plan_extraction.md (left letter first).
GRAPH = {
    "II": {"GI", "IG"},
    "GI": {"SG", "MI"},
    "IG": {"GS", "IM"},
    "SG": {"IM", "GS", "MI"},
    "GS": {"MI", "SG", "IM"},
    "MI": {"II", "GI", "IG"},
    "IM": {"II", "GI", "IG"},
}
PAPER = ["II", "GI", "SG", "IM", "II", "IG", "GS", "SG", "IM", "II"]


def synthetic(events, duration, dt=1e-3, speed=0.1):
    """Grasp series and positions for events [(time, arm, close)], arm 0 = left.

    Before each close the arm approaches for 0.4 of the time since the previous event and then
    holds still for 0.3 s; after each release it retracts for 0.15 of the time to the next event
    (so that a pause longer than min_duration separates the retract from the next approach). Returns (t, y_l, y_r, p_l, p_r)
    and the start time of each close's approach motion (the expected start of its G).
    """
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    y = [np.zeros(n), np.zeros(n)]
    velocity = [np.zeros(n), np.zeros(n)]
    approach = {}
    previous = 0.0
    since = [None, None]
    times = [e[0] for e in events] + [duration]
    for j, (time, arm, close) in enumerate(events):
        gap = time - previous
        gap_after = times[j + 1] - time
        if close:
            start = time - 0.3 - 0.4 * gap
            velocity[arm][(t >= start) & (t < time - 0.3)] = speed
            approach[j] = start
            since[arm] = time
        else:
            y[arm][(t >= since[arm]) & (t < time)] = 0.3 + 0.4 * arm
            velocity[arm][(t >= time + 0.05) & (t < time + 0.05 + 0.15 * gap_after)] = -speed
            since[arm] = None
        previous = time
    positions = []
    for arm in range(2):
        if since[arm] is not None:
            y[arm][t >= since[arm]] = 0.3 + 0.4 * arm
        p = np.zeros((n, 3))
        p[1:, 0] = np.cumsum(velocity[arm][:-1] * dt)
        p[:, 1] = 0.5 * arm
        positions.append(p)
    return (t, y[0], y[1], positions[0], positions[1]), approach


def paper_events():
    # left grasps; right grasps; left releases, right manipulates into constraint 1; right
    # releases; right grasps again; left grasps; right releases and re-grasps; left releases,
    # right manipulates into constraint 2; right releases.
    return [(10.0, 0, True), (20.0, 1, True), (30.0, 0, False), (45.0, 1, False), (55.0, 1, True),
            (65.0, 0, True), (72.0, 1, False), (80.0, 1, True), (88.0, 0, False), (105.0, 1, False)]


def expected_segments(events, t_end, approach):
    """An event-level re-implementation of the rule (no debouncing needed: clean events)."""
    hold = [False, False]
    previous = None
    pieces = []
    begin = 0.0
    for j in range(len(events) + 1):
        end = events[j][0] if j < len(events) else t_end
        nxt = events[j] if j < len(events) else None
        if not any(hold):
            if nxt is not None and nxt[2]:
                g = max(begin, approach[j])
                state = ["I", "I"]
                state[nxt[1]] = "G"
                pieces += [(begin, g, "II"), (g, end, "".join(state))]
            else:
                pieces.append((begin, end, "II"))
        elif hold[0] != hold[1]:
            a = 0 if hold[0] else 1
            state = ["I", "I"]
            if nxt is not None and nxt[1] != a and nxt[2]:
                state[a], state[1 - a] = "S", "G"
            else:
                state[a] = "M"
            pieces.append((begin, end, "".join(state)))
        else:
            pieces.append((begin, end, previous))
        previous = pieces[-1][2]
        if nxt is not None:
            hold[nxt[1]] = nxt[2]
        begin = end
    merged = []
    for b, e, s in pieces:
        if e <= b:
            continue
        if merged and merged[-1][2] == s:
            merged[-1] = (merged[-1][0], e, s)
        else:
            merged.append((b, e, s))
    return merged


def states(segments):
    return [s.left + s.right for s in segments]


def check_invariants(segments, t):
    assert segments[0].start == t[0]
    assert segments[-1].end == t[-1]
    for a, b in zip(segments, segments[1:]):
        assert a.end == b.start, (a, b)  # no gap, no overlap
        assert a.end > a.start
        assert b.left + b.right in GRAPH[a.left + a.right], (a, b)
    for s in segments:
        assert s.left + s.right in GRAPH
        assert not (s.left == "M" and s.right == "M")
        assert not (s.left in "GM" and s.right in "GM")  # one active arm at a time


def test_the_papers_sequence_from_its_grasp_series():
    inputs, approach = synthetic(paper_events(), 121.0)
    segments = dlomimic.core.segment(*inputs)
    assert states(segments) == PAPER
    check_invariants(segments, inputs[0])
    expected = expected_segments(paper_events(), 121.0, approach)
    assert [s for _, _, s in expected] == PAPER
    for got, (b, e, _) in zip(segments, expected):
        assert got.start == pytest.approx(b, abs=1.5e-3)
        assert got.end == pytest.approx(e, abs=1.5e-3)


def test_segment_fields_and_repr():
    inputs, _ = synthetic(paper_events(), 121.0)
    first = dlomimic.core.segment(*inputs)[1]
    assert (first.left, first.right) == ("G", "I")
    assert isinstance(first.start, float) and isinstance(first.end, float)
    assert repr(first) == f"Segment(start={first.start:.3f}, end={first.end:.3f}, left='G', right='I')"
    assert dlomimic.core.Segment(0.0, 1.0, "S", "G") == dlomimic.core.Segment(0.0, 1.0, "S", "G")
    with pytest.raises(dlomimic.ParameterError, match="unknown primitive 'X': expected one of G, S, M, I"):
        dlomimic.core.Segment(0.0, 1.0, "X", "G")


def test_params_defaults_and_validation():
    p = dlomimic.core.SegmentationParams()
    assert (p.min_duration, p.speed_threshold) == (0.2, 0.02)
    assert repr(p) == "SegmentationParams(min_duration=0.2, speed_threshold=0.02)"
    inputs, _ = synthetic(paper_events()[:2], 30.0, dt=0.01)
    with pytest.raises(dlomimic.ParameterError,
                       match=re.escape("SegmentationParams.speed_threshold must be finite and > 0 [m/s], got -1")):
        dlomimic.core.segment(*inputs, params=dlomimic.core.SegmentationParams(speed_threshold=-1.0))
    with pytest.raises(dlomimic.ParameterError,
                       match=re.escape("SegmentationParams.min_duration must be finite and >= 0 [s], got nan")):
        dlomimic.core.SegmentationParams(min_duration=float("nan"))
    p.min_duration = -0.5  # the fields stay writable: segment() checks them again
    with pytest.raises(dlomimic.ParameterError, match=re.escape("min_duration must be finite and >= 0 [s], got -0.5")):
        dlomimic.core.segment(*inputs, params=p)


def test_admissible_transitions_are_the_documented_graph():
    edges = dlomimic.core.admissible_transitions()
    assert len(edges) == len(set(edges))
    assert {a: {b for x, b in edges if x == a} for a, _ in edges} == GRAPH


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_chatter_shorter_than_min_duration_changes_nothing(seed):
    rng = np.random.default_rng(seed)
    inputs, _ = synthetic(paper_events(), 121.0, dt=0.002)
    t, y_l, y_r, p_l, p_r = (a.copy() for a in inputs)
    clean = dlomimic.core.segment(*inputs)
    # Flips of 2 to 150 ms (< min_duration 0.2 s) at random times and 0.3 s around every event,
    # each isolated from the others and from the events by more than min_duration (a flip is an
    # excursion from a stable value and back; see docs/plan_extraction.md).
    events = np.array([e[0] for e in paper_events()])
    centres = np.sort(list(rng.uniform(0, 120.5, 40)) + [e + d for e in events for d in (-0.5, 0.3)])
    clear = np.array([np.min(np.abs(np.concatenate([events - c, events - c - 0.15]))) > 0.25 for c in centres])
    centres = centres[clear]
    keep = np.concatenate([[True], np.diff(centres) > 0.5])
    for c in centres[keep]:
        width = rng.uniform(0.002, 0.15)
        mask = (t >= c) & (t < c + width)
        y = y_l if rng.random() < 0.5 else y_r
        y[mask] = np.where(y[mask] == 0, 0.42, 0.0)
    noisy = dlomimic.core.segment(t, y_l, y_r, p_l, p_r)
    assert noisy == clean


@st.composite
def event_sequences(draw):
    """Random valid grasp sequences: one arm changes at a time, events >= 1.5 s apart."""
    hold = [False, False]
    time = 0.0
    events = []
    for _ in range(draw(st.integers(0, 12))):
        arm = draw(st.integers(0, 1))  # toggling either arm is valid from every holding state
        time += draw(st.floats(1.5, 8.0))
        events.append((time, arm, not hold[arm]))
        hold[arm] = not hold[arm]
    duration = time + draw(st.floats(1.5, 8.0))
    return events, duration


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(event_sequences())
def test_random_valid_demonstrations_are_covered_admissible_and_follow_the_rule(sequence):
    events, duration = sequence
    dt = 0.01
    inputs, approach = synthetic(events, duration, dt=dt)
    segments = dlomimic.core.segment(*inputs)
    check_invariants(segments, inputs[0])
    expected = expected_segments(events, inputs[0][-1], approach)
    assert states(segments) == [s for _, _, s in expected]
    for got, (b, e, _) in zip(segments, expected):
        assert got.start == pytest.approx(b, abs=1.5 * dt)
        assert got.end == pytest.approx(e, abs=1.5 * dt)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_arbitrary_series_are_either_admissible_or_a_clear_error(seed):
    rng = np.random.default_rng(seed)
    n = 3000
    t = np.cumsum(rng.uniform(0.005, 0.015, n))
    runs = [np.repeat(rng.random(40) < 0.4, n // 40 + 1)[:n] for _ in range(2)]
    y = [np.where(r, rng.uniform(0.1, 1.0), 0.0) for r in runs]
    positions = [np.cumsum(rng.normal(0, 0.002, (n, 3)) * (rng.random((n, 1)) < 0.5), axis=0) for _ in range(2)]
    try:
        segments = dlomimic.core.segment(t, y[0], y[1], positions[0], positions[1])
    except dlomimic.ParameterError as e:
        assert re.search(r"inadmissible demonstration: .* at t = \d+\.\d{3} s", str(e)), str(e)
        return
    check_invariants(segments, t)


def test_both_arms_manipulating_at_once_is_an_error_naming_the_time():
    # Both hold from 12 s and release within 50 ms at 20 s: the tube was carried by both arms.
    events = [(10.0, 0, True), (12.0, 1, True), (20.0, 0, False), (20.05, 1, False)]
    inputs, _ = synthetic(events, 30.0)
    with pytest.raises(dlomimic.ParameterError, match=re.escape(
            "inadmissible demonstration: transition (S_l G_r) -> (I_l I_r) at t = 20.050 s")):
        dlomimic.core.segment(*inputs)


def test_both_arms_holding_at_the_start_is_an_error():
    n = 1000
    t = np.arange(n) * 1e-3
    with pytest.raises(dlomimic.ParameterError, match=re.escape("both arms hold the tube at t = 0.000 s")):
        dlomimic.core.segment(t, np.full(n, 0.2), np.full(n, 0.6), np.zeros((n, 3)), np.zeros((n, 3)))


@pytest.mark.parametrize("mutate, message", [
    (lambda a: a.update(y_left=a["y_left"][:-1]), "y_left has 99 samples but t has 100"),
    (lambda a: a["t"].__setitem__(50, a["t"][49]), "t[50] = 0.049000000000000002 is not greater than t[49]"),
    (lambda a: a["pos_right"].__setitem__((7, 1), np.nan), "pos_right[7, 1] = nan: positions must be finite"),
    (lambda a: a.update(pos_left=a["pos_left"][:, :2]), "pos_left must have shape (T, 3), got (100, 2)"),
    (lambda a: a.update(t=a["t"].reshape(10, 10)), "t must have shape (T,), got (10, 10)"),
    (lambda a: a["y_right"].__setitem__(3, np.inf), "y_right[3] = inf: a grasp point must be a finite arc length"),
])
def test_inputs_are_validated_with_the_array_and_sample(mutate, message):
    n = 100
    arrays = dict(t=np.arange(n) * 1e-3, y_left=np.zeros(n), y_right=np.zeros(n),
                  pos_left=np.zeros((n, 3)), pos_right=np.zeros((n, 3)))
    mutate(arrays)
    with pytest.raises(dlomimic.ParameterError, match=re.escape(message)):
        dlomimic.core.segment(**arrays)
