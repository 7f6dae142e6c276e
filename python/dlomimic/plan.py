"""The task plan extracted from one demonstration (paper Sec. III-B).

`extract_plan(demo)` segments the demonstration into combined states (`dlomimic.core.segment`, rule in
docs/plan_extraction.md) and gives each arm its primitive sequence: for M the reference chunk P_i
as a `Trajectory` (poses (n, 7), wrenches (n, 6), dt = 1 / rate_hz); for G the arc length to grasp,
the reference grasp pose at closing and the carry (the pose at the end of the grasp state); for S
the set-point pose and the demonstrated motion of every combined state it lasts through; for I the
rest pose. The plan also keeps the scene it was demonstrated in (`Plan.scene`: the tube, its
markers, the base pose), so a plan alone is everything its execution needs.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ._core import SegmentationParams, Trajectory, segment
from .recording.demonstration import Demonstration

__all__ = ["PlanStep", "SupportMotion", "Plan", "extract_plan"]

#: How long after a close the grasp point is read [s]: the median over this window ignores the
#: first contact samples, where the fingers are still settling on the tube.
GRASP_POINT_WINDOW = 0.1


@dataclass(frozen=True, eq=False)
class PlanStep:
    """One primitive of one arm, over samples [start_index, end_index] of the demonstration."""

    primitive: str  #: "G", "S", "M" or "I"
    start: float  #: [s]
    end: float  #: [s]
    start_index: int  #: first sample
    end_index: int  #: last sample (inclusive)
    reference: Trajectory | None = None  #: M: the demonstrated chunk P_i
    grasp_point: float | None = None  #: G: arc length of the tube to grasp [m]
    grasp_pose: np.ndarray | None = None  #: G: (7,) end-effector pose at closing (reference grasp)
    close_index: int | None = None  #: G: sample of the close (a G step lasts through a hand-over)
    setpoint: np.ndarray | None = None  #: S: (7,) pose held; I: (7,) rest pose
    #: G: (7,) the pose at the end of the grasp state, where the demonstration carried the tube
    #: after closing (a hand-over); None: not known (`to_task_plan` refuses the step)
    carry_to: np.ndarray | None = None
    #: S: the demonstrated motion over each combined state the Support lasts through, in time order
    motions: tuple = ()

    def __repr__(self) -> str:
        what = ""
        if self.reference is not None:
            what = f", reference {len(self.reference)} samples"
        elif self.grasp_point is not None:
            what = f", grasp point {self.grasp_point:.3f} m"
        elif self.setpoint is not None:
            what = f", set-point [{' '.join(f'{v:.3f}' for v in self.setpoint[:3])}] m"
        return (f"PlanStep({self.primitive}, {self.start:.3f}-{self.end:.3f} s, samples "
                f"{self.start_index}-{self.end_index}{what})")

    def to_dict(self) -> dict:
        """Every field as JSON-able values (poses as lists)."""
        out = {"primitive": self.primitive, "start": self.start, "end": self.end}
        if self.reference is not None:
            out["reference_samples"] = len(self.reference)
        if self.grasp_point is not None:
            out["grasp_point"] = self.grasp_point
            out["grasp_pose"] = self.grasp_pose.tolist()
            out["close_index"] = self.close_index
        if self.carry_to is not None:
            out["carry_to"] = self.carry_to.tolist()
        if self.motions:
            out["motions"] = [{"start": m.start, "end": m.end, "start_pose": m.start_pose.tolist(),
                               "end_pose": m.end_pose.tolist()} for m in self.motions]
        if self.setpoint is not None:
            out["setpoint"] = self.setpoint.tolist()
        return out


@dataclass(frozen=True, eq=False)
class SupportMotion:
    """What a Support arm did during one combined state of the demonstration: it moved from
    `start_pose` to `end_pose` (both (7,), base frame) between `start` and `end` [s]."""

    start: float  #: [s], the combined state's start
    end: float  #: [s], its end
    start_pose: np.ndarray  #: (7,)
    end_pose: np.ndarray  #: (7,)


@dataclass(frozen=True, eq=False)
class Plan:
    """The combined state sequence and each arm's primitive sequence."""

    segments: list  #: list[Segment], the combined states in time order
    left: list = field(default_factory=list)  #: list[PlanStep] of the left arm
    right: list = field(default_factory=list)  #: list[PlanStep] of the right arm
    rate_hz: float = 1000.0
    #: the scene the demonstration was recorded in (`Demonstration.scene`: tube radius, markers,
    #: base pose, ...); {} when unknown (a hand-made plan), then `run_plan` needs `scene=`
    scene: dict = field(default_factory=dict)

    def states(self) -> list[str]:
        """The combined states as "I_l I_r" strings."""
        return [f"{s.left}_l {s.right}_r" for s in self.segments]

    def __repr__(self) -> str:
        if not self.segments:
            return "Plan(no segments)"
        span = f"{self.segments[0].start:.3f}-{self.segments[-1].end:.3f} s"
        arms = "; ".join(f"{arm} {' '.join(s.primitive for s in getattr(self, arm))}" for arm in ("left", "right"))
        return f"Plan({len(self.segments)} states, {span}: {', '.join(self.states())}; {arms})"

    def to_dict(self) -> dict:
        """The segments and every step of both arms (`PlanStep.to_dict`), JSON-able."""
        return {"segments": segments_to_json(self.segments),
                "left": [s.to_dict() for s in self.left], "right": [s.to_dict() for s in self.right]}


def segments_to_json(segments) -> list[dict]:
    return [{"start": s.start, "end": s.end, "left": s.left, "right": s.right} for s in segments]


def _index(t: np.ndarray, time: float) -> int:
    """The sample at `time` (segment boundaries are sample times)."""
    k = int(np.searchsorted(t, time))
    return min(max(k, 0), t.shape[0] - 1)


def _arm_steps(demo: Demonstration, segments, arm: str) -> list[PlanStep]:
    streams = demo.arm(arm)
    t = demo.t
    steps = []
    runs = []  # (letter, start, end) of constant state of this arm
    for s in segments:
        letter = getattr(s, arm)
        if runs and runs[-1][0] == letter:
            runs[-1] = (letter, runs[-1][1], s.end)
        else:
            runs.append((letter, s.start, s.end))
    for letter, start, end in runs:
        k0, k1 = _index(t, start), _index(t, end)
        kw = {}
        if letter == "M":
            kw["reference"] = Trajectory(streams.pose[k0:k1 + 1], streams.wrench[k0:k1 + 1], 1.0 / demo.rate_hz)
        elif letter == "G":
            # The close: the start of the longest holding run within the step (a G step lasts
            # through a hand-over, and chatter may add short runs); the grasp point is read just
            # after it.
            close = k1
            holding = np.concatenate([[0], (streams.grasp_point[k0:k1 + 1] != 0).astype(int), [0]])
            held = np.flatnonzero(np.diff(holding))
            if held.size:
                starts, stops = held[0::2], held[1::2]
                close = k0 + int(starts[np.argmax(stops - starts)])
            window = streams.grasp_point[close:_index(t, t[close] + GRASP_POINT_WINDOW) + 1]
            window = window[window != 0]
            kw["close_index"] = close
            kw["grasp_point"] = float(np.median(window)) if window.size else float(streams.grasp_point[close])
            kw["grasp_pose"] = streams.pose[close].copy()
            kw["carry_to"] = streams.pose[k1].copy()
        elif letter == "S":
            kw["setpoint"] = streams.pose[k0].copy()
            kw["motions"] = tuple(_support_motion(t, streams.pose, s) for s in segments
                                  if getattr(s, arm) == "S" and start <= s.start and s.end <= end)
        else:  # I: the rest pose is where the arm waits, at the end of the idle phase
            kw["setpoint"] = streams.pose[k1].copy()
        steps.append(PlanStep(letter, float(start), float(end), k0, k1, **kw))
    return steps


def _support_motion(t: np.ndarray, poses: np.ndarray, segment) -> SupportMotion:
    return SupportMotion(float(segment.start), float(segment.end), poses[_index(t, segment.start)].copy(),
                         poses[_index(t, segment.end)].copy())


def extract_plan(demo: Demonstration, params: SegmentationParams | None = None) -> Plan:
    """Segments `demo` and builds both arms' primitive sequences (see the module docstring)."""
    segments = segment(demo.t, demo.left.grasp_point, demo.right.grasp_point,
                       np.ascontiguousarray(demo.left.pose[:, :3]), np.ascontiguousarray(demo.right.pose[:, :3]),
                       params)
    return Plan(segments=segments, left=_arm_steps(demo, segments, "left"),
                right=_arm_steps(demo, segments, "right"), rate_hz=demo.rate_hz, scene=demo.scene)
