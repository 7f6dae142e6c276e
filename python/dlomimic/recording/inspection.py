"""What a recording holds, in a few lines: `inspect_recording(path) -> RecordingSummary`
(`dlomimic inspect RECORDING.h5`).

Works on a demonstration (`dlomimic demo record`, `dlomimic teleop --out`) and on an execution
recording (`dlomimic execute ... --record`, `RunOptions(record=...)`): both are in the
demonstration schema. Read from the recorded streams only, no simulator:

- the duration (first to last sample) and the number of samples;
- the grasp and release events per arm: an arm holds the tube while its `grasp_point` stream (the
  arc length it holds, 0 = not grasped) is non-zero, the same rule the plan extraction uses; a
  grasp is the first sample of a holding run, a release the first sample after it (or the end of
  the recording: no release), and the arc length of the run is the median of its grasp points.
  Every change of the stream counts (no debouncing): a chattering grasp shows as such;
- the force per arm: the peak |f| of the measured force (`<arm>/wrench`, first three columns) over
  the whole recording and when it occurred (an execution's `ExecutionResult.peak_force` counts the
  Manipulate primitives only);
- constraint_1 / constraint_2 at the end: the values stored in the recording (`/sim` attrs, written
  by the recorder and by `run_plan`'s judge). A recording without them says None (unknown).
  Documented choice: the simulator is not used to judge a final state, since a recording does not
  hold the tube's full state (only its centreline, if at all), so a replay could not reproduce it.
"""
from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = ["GraspEvent", "ArmSummary", "RecordingSummary", "inspect_recording", "holding_runs"]

ARMS = ("left", "right")


@dataclass(frozen=True)
class GraspEvent:
    """One grasp or release of one arm, read from a recording (the fields of the virtual
    operator's own `dlomimic.simulation.operator.GraspEvent`, which it notes while it acts)."""

    t: float  #: time of the event, recorded clock [s]
    arm: str  #: "left" | "right"
    kind: str  #: "grasp" | "release"
    arc_length: float  #: arc length of the tube held by the run [m]


@dataclass(frozen=True)
class ArmSummary:
    """One arm of a recording."""

    grasps: list  #: [(start [s], end [s] or None: held to the end, arc length [m])] per holding run
    peak_force: float  #: max |f| over the recording [N]
    peak_force_t: float  #: when [s]


@dataclass(frozen=True)
class RecordingSummary:
    """The summary of one recording (see the module docstring)."""

    path: str
    kind: str  #: "demonstration" or "execution" (the recording has /execution)
    samples: int
    t_start: float  #: first sample [s]
    duration: float  #: last minus first sample [s]
    rate_hz: float
    arms: dict  #: {"left": ArmSummary, "right": ArmSummary}
    events: list  #: every GraspEvent, in time order
    constraint_1: bool | None  #: stored at the end of the recording; None: not stored
    constraint_2: bool | None
    outcome: dict = field(default_factory=dict)  #: an execution's condition, seed, reason, message

    def to_dict(self) -> dict:
        """Every field, JSON-able (`dlomimic inspect --json`)."""
        return asdict(self)

    def __str__(self) -> str:
        def flag(value):
            return "not stored" if value is None else ("reached" if value else "NOT reached")

        lines = [f"{self.kind}: {self.path}",
                 f"  duration      {self.duration:.3f} s ({self.samples} samples at {self.rate_hz:g} Hz)"]
        if self.outcome:
            lines.append(f"  outcome       {self.outcome.get('condition') or '-'}, seed {self.outcome.get('seed')}: "
                         f"{self.outcome.get('reason')} ({self.outcome.get('message')})")
        for arm in ARMS:
            summary = self.arms[arm]
            lines.append(f"  {arm:<5} arm     peak |f| {summary.peak_force:.1f} N at t = {summary.peak_force_t:.3f} s; "
                         f"{len(summary.grasps)} grasp{'s' if len(summary.grasps) != 1 else ''}")
        lines.append("  events")
        for event in self.events:
            lines.append(f"    {event.t:9.3f} s  {event.arm:<5} {event.kind:<7} at arc length {event.arc_length:.3f} m")
        if not self.events:
            lines.append("    none (no arm held the tube)")
        lines.append(f"  constraint 1  {flag(self.constraint_1)}")
        lines.append(f"  constraint 2  {flag(self.constraint_2)}")
        return "\n".join(lines)


def holding_runs(t: np.ndarray, grasp_point: np.ndarray) -> list[tuple[float, float | None, float]]:
    """The holding runs of one arm: [(start [s], end [s] or None, arc length [m])], where `end` is
    the time of the first sample after the run (None: held to the end of the recording) and the
    arc length is the median of the run's grasp points."""
    holding = np.concatenate([[0], (np.asarray(grasp_point) != 0).astype(np.int8), [0]])
    edges = np.flatnonzero(np.diff(holding))
    runs = []
    for start, stop in zip(edges[0::2], edges[1::2]):
        end = float(t[stop]) if stop < len(t) else None
        runs.append((float(t[start]), end, float(np.median(grasp_point[start:stop]))))
    return runs


def _stored_flag(attrs, name: str) -> bool | None:
    return bool(attrs[name]) if name in attrs else None


def inspect_recording(path: str | os.PathLike, *, plot: str | os.PathLike | None = None) -> RecordingSummary:
    """The summary of the recording at `path` (a demonstration or an execution recording); with
    `plot`, also draws the grasping sequence there (PNG, `dlomimic.figures.plot_grasp_sequence`).

    Raises DemonstrationError (a dlomimic.Error) for a file that is not a readable recording, with
    the path and what is wrong."""
    from .demonstration import Demonstration
    from .execution import read_execution

    demo = Demonstration.load(path)
    t = demo.t
    arms, events, forces = {}, [], {}
    for arm in ARMS:
        streams = demo.arm(arm)
        runs = holding_runs(t, streams.grasp_point)
        force = forces[arm] = np.linalg.norm(streams.wrench[:, :3], axis=1)
        k = int(np.argmax(force)) if force.size else 0
        arms[arm] = ArmSummary(grasps=[list(run) for run in runs], peak_force=float(force[k]) if force.size else math.nan,
                               peak_force_t=float(t[k]) if force.size else math.nan)
        for start, end, arc_length in runs:
            events.append(GraspEvent(start, arm, "grasp", arc_length))
            if end is not None:
                events.append(GraspEvent(end, arm, "release", arc_length))
    events.sort(key=lambda event: (event.t, ARMS.index(event.arm), event.kind))
    attrs = demo.sim.attrs if demo.sim is not None else {}
    execution = read_execution(path)
    outcome = {}
    if execution is not None and execution["result"] is not None:
        outcome = {key: execution["result"].get(key) for key in ("condition", "seed", "reason", "message")}
    summary = RecordingSummary(
        path=os.fspath(path), kind="execution" if execution is not None else "demonstration",
        samples=int(demo.n_samples), t_start=float(t[0]) if t.size else math.nan, duration=float(demo.duration),
        rate_hz=float(demo.rate_hz), arms=arms, events=events,
        constraint_1=_stored_flag(attrs, "constraint_1"), constraint_2=_stored_flag(attrs, "constraint_2"),
        outcome=outcome)
    if plot is not None:
        from ..figures import plot_grasp_sequence

        plot_grasp_sequence(summary, t, forces, plot)
    return summary
