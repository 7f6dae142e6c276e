"""Where a failing trial failed (dlomimic.experiments.failures), from hand-made trial lines of
each kind: an early stop (safety stop, lost support) with and without the stop state, a plan that
ran to its end without a constraint (never inserted, or lost in a named state)."""
from __future__ import annotations

from dlomimic.experiments.failures import failure_location, step_names, succeeded


def test_failure_locations_from_trial_lines():
    done = {"constraint_1": True, "constraint_2": True, "reason": "done"}
    assert failure_location(done) is None
    assert failure_location(done | {"constraint_2": False, "constraint_2_time_s": None}) == "plan done: c2 never inserted"
    events = [{"t": 40.0, "step": 4, "constraint_1": True, "constraint_2": False},
              {"t": 60.0, "step": 6, "constraint_1": False, "constraint_2": False}]
    names = {6: "G_l S_r"}
    lost = done | {"constraint_1": False, "constraint_2": False, "constraint_1_time_s": 40.0,
                   "constraint_2_time_s": None, "constraint_events": events}
    assert failure_location(lost, names) == "plan done: c1 lost in G_l S_r, c2 never inserted"
    stop = {"constraint_1": True, "constraint_2": False, "reason": "safety_stop",
            "safety_stop": {"step": 5, "state": "G_l S_r", "arm": "left", "force_n": 98.0, "t_s": 55.0}}
    assert failure_location(stop) == "safety stop in G_l S_r (left arm)"
    support = {"constraint_1": True, "constraint_2": False, "reason": "support_lost", "stop_step": 7,
               "stop_state": "S_l G_r"}
    assert failure_location(support) == "support lost in S_l G_r"
    # A line from before stop_state existed: the state index from states_reached, named by other lines.
    old = {"constraint_1": False, "constraint_2": False, "reason": "support_lost", "states_reached": 8}
    assert failure_location(old) == "support lost in state #7"
    assert step_names([support, stop]) == {7: "S_l G_r", 5: "G_l S_r"}
    assert failure_location(old, step_names([support, stop])) == "support lost in S_l G_r"
    assert succeeded(done) and not succeeded(old)
    assert not succeeded({"constraint_1": True, "constraint_2": False})  # a line without `success`
