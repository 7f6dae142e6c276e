"""Each insertion on its own (dlomimic.execution.insertions): first times, steps and losses from constraint
events, against hand-worked series."""
import pytest

import dlomimic
from dlomimic.execution.insertions import Insertion, insertion_fields, insertions


def event(t, c1, c2, step=None):
    e = {"t": t, "constraint_1": c1, "constraint_2": c2}
    if step is not None:
        e["step"] = step
    return e


def test_two_insertions_in_their_own_states():
    events = [event(0.0, False, False, 0), event(24.0, True, False, 3), event(70.0, True, True, 8)]
    assert insertions(events) == [Insertion(1, 24.0, 3, False, None), Insertion(2, 70.0, 8, False, None)]
    assert insertion_fields(events) == {
        "constraint_1_time_s": 24.0, "constraint_1_step": 3, "constraint_1_lost": False,
        "constraint_2_time_s": 70.0, "constraint_2_step": 8, "constraint_2_lost": False}


def test_a_loss_counts_even_when_the_constraint_is_regained():
    # The inline layout's pattern: the first insertion lays the tube into both, the re-grasp lifts
    # it out of constraint 2, the second Manipulate puts it back.
    events = [event(26.0, True, True, 3), event(44.0, True, False, 5), event(66.0, True, True, 8)]
    first, second = insertions(events)
    assert (first.first_time_s, first.lost) == (26.0, False)
    assert (second.first_time_s, second.first_step, second.lost, second.lost_time_s) == (26.0, 3, True, 44.0)


def test_never_inserted_and_no_events():
    assert insertions([]) == [Insertion(1, None, None, False, None), Insertion(2, None, None, False, None)]
    # Without "step" (a demonstration's events) the step is None.
    assert insertions([event(0.0, False, False), event(5.0, True, False)])[0] == Insertion(1, 5.0, None, False, None)


def test_bad_events_are_named():
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^constraint event 1 has no 'constraint_2'; expected keys t, constraint_1, constraint_2$"):
        insertions([event(0.0, False, False), {"t": 1.0, "constraint_1": True}])
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^constraint events must be in time order; event 1 at t = 1.0 s follows t = 2.0 s$"):
        insertions([event(2.0, True, False), event(1.0, True, True)])
