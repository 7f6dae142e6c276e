"""Each insertion on its own: from the changes of `Simulator.constraint_status()` seen
during a run, when each constraint first held the tube and whether it let it go again.

A run's success is the final configuration (both constraints hold the tube at the end:
`ExecutionResult.constraint_1/2`); these figures say how it got there: on the offset testbed
layout the first Manipulate must insert into constraint 1 only and the second into constraint 2,
with constraint 1 kept.

Events are dicts `{"t": [s], "constraint_1": bool, "constraint_2": bool}` (optionally `"step"`,
the combined-state index of the plan), in time order, one per observed change of the status, as
`ExecutionResult.constraint_events` and `DemonstrationResult.constraint_events` hold them. A
status not in any event before the first one is False (nothing inserted at the start). The events
are samples (every 2 s of an execution, every 0.25 s of a demonstration): a loss shorter than the
sampling period may go unseen.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping

from .._core import ParameterError

__all__ = ["Insertion", "insertions", "insertion_fields"]


@dataclass(frozen=True)
class Insertion:
    """How one constraint was reached during a run."""

    constraint: int  #: 1 or 2
    first_time_s: float | None  #: time it first held the tube [s]; None: never
    first_step: int | None  #: combined-state index at that time (None: never, or not recorded)
    lost: bool  #: it held the tube at some time and later did not (even if it got it back)
    lost_time_s: float | None  #: first time it let the tube go after holding it [s]; None: never


def insertions(events: Iterable[Mapping], constraints: int = 2) -> list[Insertion]:
    """One Insertion per constraint 1..`constraints` from a series of constraint events."""
    events = list(events)
    first: dict[int, tuple[float, int | None]] = {}
    lost: dict[int, float] = {}
    previous_t = -float("inf")
    for index, event in enumerate(events):
        try:
            t = float(event["t"])
            flags = [bool(event[f"constraint_{i}"]) for i in range(1, constraints + 1)]
        except KeyError as missing:
            raise ParameterError(f"constraint event {index} has no {missing}; expected keys t, "
                                 + ", ".join(f"constraint_{i}" for i in range(1, constraints + 1))) from None
        if t < previous_t:
            raise ParameterError(f"constraint events must be in time order; event {index} at t = {t} s "
                                 f"follows t = {previous_t} s")
        previous_t = t
        for i, holds in enumerate(flags, start=1):
            if holds and i not in first:
                step = event.get("step")
                first[i] = (t, None if step is None else int(step))
            elif not holds and i in first and i not in lost:
                lost[i] = t
    return [Insertion(constraint=i, first_time_s=first[i][0] if i in first else None,
                      first_step=first[i][1] if i in first else None, lost=i in lost,
                      lost_time_s=lost.get(i))
            for i in range(1, constraints + 1)]


def insertion_fields(events: Iterable[Mapping]) -> dict:
    """The flat fields of ExecutionResult / a trial line: `constraint_<i>_time_s`,
    `constraint_<i>_step` and `constraint_<i>_lost` for constraints 1 and 2."""
    fields = {}
    for insertion in insertions(events):
        name = f"constraint_{insertion.constraint}"
        fields[f"{name}_time_s"] = insertion.first_time_s
        fields[f"{name}_step"] = insertion.first_step
        fields[f"{name}_lost"] = insertion.lost
    return fields
