"""The force figures of an execution, from the TaskRunner's
statistics of every recorded cycle: the peak |f| per arm and primitive kind and over the whole
execution, the peak internal force while both hands hold the tube, and where a safety stop
happened. Definitions (the internal force's formula and sign): docs/execution.md.

`force_fields(runner, task)` gives the ExecutionResult fields; `peak_by_kind(result)` the peak per
kind over both arms of a result dict, None for a result recorded before the fields existed (old
trial lines load) or a kind that never ran.
"""
from __future__ import annotations

from typing import Any, Mapping

__all__ = ["KINDS", "force_fields", "peak_by_kind", "state_name"]

KINDS = ("G", "S", "M", "I")


def state_name(task, step: int) -> str:
    """The combined state of `task.steps[step]` as written in the recording, e.g. "G_l S_r"."""
    s = task.steps[step]
    return f"{s.left.kind}_l {s.right.kind}_r"


def force_fields(runner, task) -> dict[str, Any]:
    """ExecutionResult's force fields from a finished `TaskRunner` on `task`."""
    by_kind = runner.peak_force_by_kind
    peaks = [f for arm in by_kind.values() for f in arm.values() if f is not None]
    internal = runner.internal_force_peak
    stop = runner.safety_stop
    return {
        "peak_force_by_kind": by_kind,
        "peak_force_total": max(peaks) if peaks else None,
        "internal_force_peak": None if internal is None else internal["force"],
        "internal_force_time_s": None if internal is None else internal["time"],
        "internal_force_step": None if internal is None else internal["step"],
        "internal_force_state": None if internal is None else state_name(task, internal["step"]),
        "internal_force_offset_peak_m": runner.internal_force_offset_peak,
        "safety_stop": None if stop is None else {
            "step": stop["step"], "state": state_name(task, stop["step"]), "arm": stop["arm"],
            "force_n": stop["force"], "t_s": stop["time"]},
    }


def peak_by_kind(result: Mapping[str, Any]) -> dict[str, float | None]:
    """{"G": .., "S": .., "M": .., "I": ..}: the peak |f| [N] of each kind over both arms of a
    result dict (ExecutionResult.to_dict() or a trial line's result); None where unknown."""
    by_kind = result.get("peak_force_by_kind") or {}
    out = {}
    for kind in KINDS:
        values = [arm.get(kind) for arm in by_kind.values() if arm.get(kind) is not None]
        out[kind] = max(values) if values else None
    return out
