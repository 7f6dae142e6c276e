"""`SessionHook`: how a robot or a caller observes a `run_plan` session (the simulator's state log,
a progress bar, a simulated execution's fields) without the loop knowing it."""
from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .result import ExecutionResult

__all__ = ["SessionHook"]


class SessionHook:
    """An observer of a `run_plan` session: what a robot or a caller adds to the loop without the
    loop knowing it (the simulator's state log, a progress bar, the fields of a simulated
    execution). Every method is optional; run_plan calls them for each hook, in order."""

    def recording_started(self, chunk_cycles: int) -> dict:
        """The session is recorded; at most `chunk_cycles` cycles pass between two
        `block_written` calls. Returns extra `DemonstrationWriter` keywords."""
        return {}

    def block_written(self, writer) -> None:
        """A block of cycles went to the recording's `writer`."""

    def chunk_done(self, demo_time_s: float, demo_duration_s: float) -> None:
        """The runner returned, with the plan at `demo_time_s` of its `demo_duration_s` [s]."""

    def session_ended(self) -> None:
        """The loop ended (the robot is held or done); called before the result is made."""

    def result(self, result: ExecutionResult) -> ExecutionResult:
        """The result, which a hook may complete, before it is stored in the recording."""
        return result
