"""Where a trial failed: one short label per failing trial, from what its trial line holds.

A trial fails when constraint 1 or 2 does not hold the tube at the end (`success` false). The label
says where:

- the session stopped early (reason other than "done"): "safety stop in G_l S_r (left arm)",
  "support lost in S_l G_r", "grasp failed in G_l I_r", ...: the reason and the combined state it
  stopped in (`safety_stop["state"]`, or `stop_state`, or the name of the state index
  `states_reached - 1` as other lines of the same plan name it, else "state #k");
- the plan ran to its end: what is missing, "plan done: c2 never inserted", "plan done: c1 lost
  in S_l G_r" (the combined state of the constraint event in which the judge first saw it let the
  tube go; the events are sampled every 2 s of robot time, `dlomimic.execution.insertions`).

Trial lines from before a field existed still get a label from what they have.
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping

from .._core import RunReason

__all__ = ["failure_location", "step_names", "succeeded"]


def step_names(results: Iterable[Mapping[str, Any]]) -> dict[int, str]:
    """{combined-state index: name} as the results name them (a safety stop's, the internal
    force's or the stop's state): lines that lack a name borrow it from lines of the same plan."""
    names: dict[int, str] = {}
    for result in results:
        stop = result.get("safety_stop") or {}
        for step, name in ((stop.get("step"), stop.get("state")),
                           (result.get("internal_force_step"), result.get("internal_force_state")),
                           (result.get("stop_step"), result.get("stop_state"))):
            if step is not None and name:
                names.setdefault(int(step), str(name))
    return names


def _state(step: int | None, names: Mapping[int, str]) -> str:
    if step is None:
        return "an unknown state"
    return names.get(int(step), f"state #{int(step)}")


def succeeded(result: Mapping[str, Any]) -> bool:
    """Both constraints at the end: the result's `success`, or both flags for lines without it."""
    return bool(result.get("success", bool(result.get("constraint_1")) and bool(result.get("constraint_2"))))


def failure_location(result: Mapping[str, Any], names: Mapping[int, str] | None = None) -> str | None:
    """The label of a failing trial's result (see the module), None if it succeeded. `names`:
    `step_names` of the other results of the study, for lines without a stop state."""
    if succeeded(result):
        return None
    names = names or {}
    name = str(result.get("reason") or result.get("status") or "")
    reason = RunReason.__members__.get(name)  # None: a line without one, or an executor's error
    if name and reason != RunReason.done:
        stop = result.get("safety_stop")
        if reason == RunReason.safety_stop and stop:
            return f"safety stop in {stop.get('state') or _state(stop.get('step'), names)} ({stop.get('arm', '?')} arm)"
        if result.get("stop_state"):
            where = str(result["stop_state"])
        elif result.get("stop_step") is not None:
            where = _state(result["stop_step"], names)
        elif result.get("states_reached"):
            where = _state(int(result["states_reached"]) - 1, names)
        else:
            where = "an unknown state"
        return f"{name.replace('_', ' ')} in {where}"
    missing = []
    for constraint in (1, 2):
        if result.get(f"constraint_{constraint}"):
            continue
        lost_step = _lost_step(result.get("constraint_events") or [], constraint)
        if result.get(f"constraint_{constraint}_time_s") is None and lost_step is None:
            missing.append(f"c{constraint} never inserted")
        else:
            missing.append(f"c{constraint} lost in {_state(lost_step, names)}")
    return ("plan done: " if reason == RunReason.done else "") + (", ".join(missing) or "not both constraints")


def _lost_step(events: Iterable[Mapping[str, Any]], constraint: int) -> int | None:
    """The combined-state index of the first event in which `constraint` let the tube go after
    holding it; None if it never did (or the events carry no step)."""
    held = False
    for event in events:
        holds = bool(event.get(f"constraint_{constraint}"))
        if holds:
            held = True
        elif held:
            return None if event.get("step") is None else int(event["step"])
    return None
