"""What a session returns: `ExecutionResult` (`run_plan`'s fields; `dlomimic.execute` fills the
simulation's) and `REASONS`, every `RunReason` a result can carry."""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

from .._core import ParameterError, RunReason

__all__ = ["ExecutionResult", "REASONS"]

#: Every reason an ExecutionResult can carry (the runner's pauses never end a session).
REASONS = (RunReason.done, RunReason.grasp_failed, RunReason.marker_not_found, RunReason.safety_stop,
           RunReason.physics_error, RunReason.timeout, RunReason.support_lost, RunReason.invalid_input,
           RunReason.robot_fault, RunReason.interrupted)


@dataclass
class ExecutionResult:
    """Outcome of one execution (`run_plan`; `dlomimic.execute` fills the simulation's fields)."""

    condition: str  #: Table I condition ("zero", "normal", "high"); "" for run_plan on its own
    seed: int | None  #: the perturbation seed (execute); None otherwise
    constraint_1: bool | None  #: the judge's first flag at the end (tube through constraint 1); None: no judge
    constraint_2: bool | None  #: ... its second flag
    time_s: float  #: execution time (robot time from the first to the last cycle) [s]
    perturbation: dict  #: Perturbation as a dict (execute); {} otherwise
    peak_force: float  #: max |f| measured during Manipulate, both arms [N] (the figure of the old tables)
    reason: RunReason  #: why the session stopped: one of REASONS (to_dict() gives its name)
    message: str  #: the runner's message ("plan done", or what went wrong, with the robot time)
    states_reached: int  #: combined states entered (of states_total)
    states_total: int
    wall_time_s: float  #: wall-clock time of the execution [s]
    path: str | None = None  #: the recorded execution (demonstration schema), if recorded
    #: per grasp (per look): arm, arc length, time, position, axis, perception; a re-grasp retry
    #: (TaskRunnerParams.grasp_retries) adds attempt (1, 2, ...) and after (why the try before failed)
    grasps: list = field(default_factory=list)
    #: Every change of the judge's flags seen during the run: t [s], the combined-state index
    #: `step` and both flags; tells which primitive inserted what.
    constraint_events: list = field(default_factory=list)
    #: Where the wall time went [s] (`dlomimic bench execution` reads it): wall_s, loop_s (the C++
    #: 1 kHz loop, TaskRunner.run), vision_s and vision_per_grasp (the locator; a VisionLocator's
    #: capture_s and detect_s), recording_s (draining blocks, HDF5), python_s (the rest);
    #: `dlomimic.execute` adds control_s, physics_s, sense_s, runner_s, the cycles and the mean
    #: contacts, constraint rows and solver iterations per step.
    timing: dict = field(default_factory=dict)
    #: realtime=True: cycles, overruns, max_cycle_s, p99_cycle_s, max_overrun_s; None otherwise.
    pacing: dict | None = None
    #: Each insertion on its own (`dlomimic.execution.insertions`, from constraint_events, so to the judge's
    #: check interval): robot time constraint 1 / 2 first held the tube [s] (None: never), the
    #: combined-state index then, and whether it let the tube go again afterwards.
    constraint_1_time_s: float | None = None
    constraint_1_step: int | None = None
    constraint_1_lost: bool = False
    constraint_2_time_s: float | None = None
    constraint_2_step: int | None = None
    constraint_2_lost: bool = False
    #: The forces of every recorded cycle (dlomimic.execution.forces, docs/execution.md), [N]:
    #: peak |f| per arm and primitive kind, {"left": {"G", "S", "M", "I"}, "right": {...}}, None
    #: where the arm never ran that kind; over the whole execution, both arms, every kind.
    peak_force_by_kind: dict = field(default_factory=dict)
    peak_force_total: float | None = None
    #: The internal force f_int between the hands while both hold the tube, at its largest |f_int|
    #: [N] (signed: + the hands pull the tube apart, - they push it together), the robot time [s],
    #: the combined-state index and its name ("S_l M_r"); None if both hands never held it.
    internal_force_peak: float | None = None
    internal_force_time_s: float | None = None
    internal_force_step: int | None = None
    internal_force_state: str | None = None
    #: With TaskRunnerParams.internal_force_band: the largest offset the Support yielded by along
    #: the line between the hands [m]; None when the regulation is off.
    internal_force_offset_peak_m: float | None = None
    #: With TaskRunnerParams.register_references: the registration's offset [m] (base frame, (3,)
    #: as a list: x, y of the first grasp's `grasps[i]["offset"]`, z = 0); None when it is off.
    reference_offset_m: list | None = None
    #: Where a safety stop happened: step (combined-state index), state ("G_l S_r"), arm (the one
    #: with the larger |f| in the stopping cycle), force_n [N], t_s (robot time [s]); None otherwise.
    safety_stop: dict | None = None
    #: Where the session stopped when it did not run the plan to its end (reason other than
    #: "done"): the combined-state index it was in and its name ("S_l G_r"); None after "done".
    stop_step: int | None = None
    stop_state: str | None = None

    def __post_init__(self) -> None:
        if isinstance(self.reason, str):  # read back from a recording or a trial line
            if self.reason not in RunReason.__members__:
                raise ParameterError(f"ExecutionResult.reason must be a dlomimic.RunReason, got {self.reason!r}")
            self.reason = RunReason.__members__[self.reason]
        elif not isinstance(self.reason, RunReason):
            raise ParameterError(f"ExecutionResult.reason must be a dlomimic.RunReason, got {self.reason!r}")

    @property
    def success(self) -> bool:
        return bool(self.constraint_1) and bool(self.constraint_2)

    def __repr__(self) -> str:
        def flag(value):
            return "-" if value is None else ("yes" if value else "no")

        return (f"ExecutionResult({self.condition or 'run_plan'}, seed {self.seed}: constraint 1 "
                f"{flag(self.constraint_1)}, constraint 2 {flag(self.constraint_2)}, "
                f"{self.time_s:.1f} s, peak force {self.peak_force:.1f} N, {self.states_reached}/"
                f"{self.states_total} states, stop {self.reason.name}: {self.message}; wall {self.wall_time_s:.1f} s)")

    def to_dict(self) -> dict:
        """Every field (perturbation, grasps, constraint events included), JSON-able; the reason
        as its name ("done")."""
        return asdict(self) | {"reason": self.reason.name}
