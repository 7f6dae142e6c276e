"""One session loop for any robot: ``run_plan(plan, robot, locator) -> ExecutionResult``.

`run_plan` drives a task plan on a `dlomimic.RobotInterface` (the simulator's `SimRobot`, a C++
hardware backend, or a Python subclass wrapping a vendor SDK) through the C++ `TaskRunner` (1 kHz
loop, GIL released while it runs C++ code). It handles:

- the look-and-move pauses: at the start of every Grasp the runner returns and the `locator`
  (dlomimic.perception) gives the grasp pose, or raises MarkerNotFound (reason `marker_not_found`);
- the recording (`record=PATH`) in the demonstration schema, with the execution's extras
  (`dlomimic.execution_recording`: the combined state of every sample, the result, the haptic
  primitives' logs) and, when the robot is a `SimRobot`, the simulator state at 25 Hz for
  `dlomimic.render` (`dlomimic.state_recording`, drained with every block);
- an optional task judge, `judge() -> (bool, bool)` (the simulator's `constraint_status`), checked
  between chunks of cycles (every 2 s of robot time; every 50 ms with `realtime`) and at the end;
- the progress bar and the result;
- real-time pacing (`realtime=True`): every cycle is paced to the wall clock at `robot.period()`
  (C++ CyclePacer); `result.pacing` gives cycles, deadline overruns, max and p99 cycle time;
- where the wall time went, in `result.timing` (every run): the C++ loop, vision per grasp, the
  recording and the rest (`dlomimic.execute` adds the simulated robot's split of the loop);
- fault containment: on an exception raised by the robot's methods, a non-finite state (pose,
  wrench, gripper opening or command), an overrun longer than `max_overrun` (realtime only) or
  Ctrl-C, both arms are commanded to hold their current pose (the last finite recorded pose if the
  state is not finite; grippers unchanged: no gripper command is sent), the recording is closed
  (it loads with every cycle up to the fault) and the result says `robot_fault` (or `interrupted`)
  with a message naming the call, the robot time and the exception. Any other exception (from the
  locator, the judge, the writer) gets the same stop and closed recording and is then re-raised.
  The hold is commanded, not stepped: the robot's driver holds it (as it holds every command
  between cycles) once `run_plan` has returned.
"""
from __future__ import annotations

import copy
import math
import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ._core import CyclePacer, PacerClock, ParameterError, RobotError, TaskPlan, TaskRunner, TaskRunnerParams
from ._core import sim as _sim
from .force_figures import force_fields, state_name
from .insertions import insertion_fields
from .overrun_policy import DEFAULT_MAX_OVERRUN
from .perception import MarkerNotFound

__all__ = ["ExecutionResult", "run_plan", "DEFAULT_MAX_OVERRUN", "REASONS"]

ARMS = ("left", "right")
#: Cycles per `TaskRunner.run` call: the judge and the progress bar are updated between calls;
#: realtime uses short chunks so that Ctrl-C stops the robot within 50 ms.
_CHUNK_CYCLES = 2000
_REALTIME_CHUNK_S = 0.05
#: Every reason an ExecutionResult can carry.
REASONS = ("done", "grasp_failed", "marker_not_found", "safety_stop", "physics_error", "timeout",
           "support_lost", "invalid_input", "robot_fault", "interrupted")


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
    reason: str  #: why the session stopped: one of REASONS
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
    #: Each insertion on its own (`dlomimic.insertions`, from constraint_events, so to the judge's
    #: check interval): robot time constraint 1 / 2 first held the tube [s] (None: never), the
    #: combined-state index then, and whether it let the tube go again afterwards.
    constraint_1_time_s: float | None = None
    constraint_1_step: int | None = None
    constraint_1_lost: bool = False
    constraint_2_time_s: float | None = None
    constraint_2_step: int | None = None
    constraint_2_lost: bool = False
    #: The forces of every recorded cycle (dlomimic.force_figures, docs/execution.md), [N]:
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

    @property
    def success(self) -> bool:
        return bool(self.constraint_1) and bool(self.constraint_2)

    def __repr__(self) -> str:
        def flag(value):
            return "-" if value is None else ("yes" if value else "no")

        return (f"ExecutionResult({self.condition or 'run_plan'}, seed {self.seed}: constraint 1 "
                f"{flag(self.constraint_1)}, constraint 2 {flag(self.constraint_2)}, "
                f"{self.time_s:.1f} s, peak force {self.peak_force:.1f} N, {self.states_reached}/"
                f"{self.states_total} states, stop {self.reason}: {self.message}; wall {self.wall_time_s:.1f} s)")

    def to_dict(self) -> dict:
        """Every field (perturbation, grasps, constraint events included), JSON-able."""
        return asdict(self)


class _RobotFault(Exception):
    """A robot call failed (raised by the robot or by the C++ loop on its behalf)."""

    def __init__(self, call: str, error: BaseException):
        super().__init__(call)
        self.call, self.error = call, error

    def describe(self) -> str:
        if isinstance(self.error, RobotError):  # names the call already
            return str(self.error)
        return f"{self.call} raised {type(self.error).__name__}: {self.error}"


def _robot(call: str, fn: Callable, *args):
    """Calls into the robot (directly or through the runner); any exception becomes _RobotFault."""
    try:
        return fn(*args)
    except KeyboardInterrupt:
        raise
    except Exception as error:
        raise _RobotFault(call, error) from error


def _as_task_plan(plan) -> TaskPlan:
    if isinstance(plan, TaskPlan):
        return plan
    from .plan import Plan

    if isinstance(plan, Plan):
        from .task_plan import to_task_plan

        return to_task_plan(plan)
    raise ParameterError(f"run_plan: plan must be a dlomimic.TaskPlan or a dlomimic.Plan, got {type(plan).__name__}")


class _Recording:
    """The drained recording blocks: the writer (if recording), the step index per sample, the
    last finite pose per arm (the hold pose of a non-finite state) and, for a simulated robot, the
    simulator's state log (`simulator`, None otherwise)."""

    def __init__(self, record, scene, overwrite: bool = False, simulator=None, drain_interval: float = 0.0):
        self.writer = None
        self.simulator = None
        if record is not None:
            from .demonstration import DemonstrationWriter

            state = {}
            if simulator is not None:
                from .state_recording import start_state_log

                self.simulator = simulator
                state = start_state_log(simulator, drain_interval)
            self.writer = DemonstrationWriter(record, scene if scene is not None else "{}", overwrite=overwrite,
                                              **state)
        self.steps: list[np.ndarray] = []
        self.last_pose: dict[str, np.ndarray] = {}
        self.seconds = 0.0  # spent draining [s]

    def drain(self, runner) -> None:
        if not runner.block_size:
            return
        start = time.perf_counter()
        try:
            self._drain(runner)
        finally:
            self.seconds += time.perf_counter() - start

    def _drain(self, runner) -> None:
        block = runner.block()
        self.steps.append(block.pop("step").astype(np.int32))
        for arm in ARMS:
            self.last_pose[arm] = block[f"{arm}/pose"][-1].copy()
        if self.writer is not None:
            self.writer.append_block(block)
            if self.simulator is not None:
                from .state_recording import drain_state_log

                drain_state_log(self.simulator, self.writer)
        runner.clear_block()

    def stop_state_log(self) -> None:
        if self.simulator is not None:
            self.simulator.stop_state_log()

    def step_array(self) -> np.ndarray:
        return np.concatenate(self.steps) if self.steps else np.zeros(0, np.int32)


def _hold(robot, recording: _Recording) -> list[str]:
    """Commands both arms to hold their current pose; returns what could not be done."""
    problems = []
    for arm in ARMS:
        try:
            pose = np.asarray(robot.state(arm).pose, float)
        except Exception as error:
            pose, reason = None, f"state('{arm}') raised {type(error).__name__}: {error}"
        else:
            reason = f"the {arm} arm's pose is not finite"
        if pose is None or not np.all(np.isfinite(pose)):
            pose = recording.last_pose.get(arm)
            if pose is None:
                problems.append(f"{reason} and no pose was recorded: not held")
                continue
        try:
            robot.command_pose(arm, pose)
        except Exception as error:
            problems.append(f"command_pose('{arm}') of the hold raised {type(error).__name__}: {error}")
    hold = getattr(robot, "hold", None)
    if callable(hold):  # a driver that sends commands only with step() (RemoteRobot) sends the hold now
        try:
            if hold() is False:
                problems.append("the robot did not acknowledge the hold (its own watchdog holds the arms)")
        except Exception as error:
            problems.append(f"hold() raised {type(error).__name__}: {error}")
    return problems


def _pacing(pacer) -> dict | None:
    if pacer is None:
        return None
    t = pacer.timing()
    return {"cycles": int(t.cycles), "overruns": int(t.overruns), "max_cycle_s": float(t.max_cycle),
            "p99_cycle_s": float(t.p99_cycle), "max_overrun_s": float(t.max_overrun)}


def run_plan(plan, robot, locator, *, params: TaskRunnerParams | None = None,
             record: str | os.PathLike | None = None, realtime: bool = False, progress: bool = False,
             timeout: float | None = None, judge: Callable[[], Sequence[bool]] | None = None,
             scene: Mapping[str, Any] | str | None = None, max_overrun: float | None = None,
             progress_label: str = "run_plan",
             annotate: Callable[[ExecutionResult], ExecutionResult] | None = None,
             overwrite: bool = False, clock: PacerClock | None = None) -> ExecutionResult:
    """Runs `plan` on `robot` to the end (or to the first failure) and returns the result.

    plan: a `dlomimic.TaskPlan` or a `dlomimic.Plan` (converted with `to_task_plan`).
    robot: a `dlomimic.RobotInterface` (C++ backend or Python subclass); its poses are in its base
        frame, and so are the plan's and the locator's.
    locator: ``locate(arm, grasp_spec) -> (7,)`` (dlomimic.perception.VisionLocator / OracleLocator).
    params: TaskRunnerParams (copied; default TaskRunnerParams()). timeout [s] of robot time
        overrides params.timeout.
    record: path of an HDF5 file for the execution in the demonstration schema; `scene` (dict or
        JSON text) is stored as its scene attribute. It is written under a temporary name and
        renamed when complete; an existing file is refused unless `overwrite`.
    realtime: pace the cycles to the wall clock; `max_overrun` [s] bounds a deadline overrun
        (math.inf: none ends the session); None: the robot's policy (`dlomimic.overrun_policy`: a
        robot in lockstep, `robot.lockstep`, may wait; any other gets DEFAULT_MAX_OVERRUN).
        `clock`: the pacer's clock instead (a `dlomimic.ManualPacerClock`: deterministic pacing in
        tests); only with realtime.
    judge: optional task judge ``judge() -> (bool, bool)`` (e.g. `Simulator.constraint_status`).
    annotate: optional ``annotate(result) -> result``, applied before the result is stored in the
        recording (`dlomimic.execute` adds the condition, the seed and the perturbation).
    """
    task = _as_task_plan(plan)
    if not callable(getattr(locator, "locate", None)):
        raise ParameterError(f"run_plan: locator must have a locate(arm, grasp_spec) method, got "
                             f"{type(locator).__name__}")
    if judge is not None and not callable(judge):
        raise ParameterError(f"run_plan: judge must be callable, got {type(judge).__name__}")
    if max_overrun is None:
        from .overrun_policy import max_overrun_for

        max_overrun = max_overrun_for(robot)
    if not (isinstance(max_overrun, (int, float)) and not math.isnan(max_overrun) and max_overrun >= 0):
        raise ParameterError(f"run_plan: max_overrun must be >= 0 s (math.inf: never), got {max_overrun!r}")
    if clock is not None and not (realtime and isinstance(clock, PacerClock)):
        raise ParameterError(f"run_plan: clock must be a dlomimic.PacerClock, with realtime=True; got "
                             f"{type(clock).__name__} with realtime={realtime!r}")
    rp = copy.copy(params) if params is not None else TaskRunnerParams()
    if timeout is not None:
        rp.timeout = timeout
    runner = TaskRunner(robot, task, rp)
    simulator = robot.simulator if isinstance(robot, _sim.SimRobot) else None
    # The runner returns at least every _CHUNK_CYCLES cycles (or when its block is full): the
    # state log holds that much simulated time.
    drain_interval = _CHUNK_CYCLES * simulator.timestep if simulator is not None else 0.0
    recording = _Recording(record, scene, overwrite, simulator, drain_interval)
    grasps: list[dict] = []
    constraint_events: list[dict] = []
    pacer = None
    bar = None
    demo_duration = task.steps[-1].end - task.steps[0].start
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(demo_duration, 1), unit="s", desc=progress_label, leave=False,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s(demo) [{elapsed}]")
    wall0 = time.perf_counter()
    loop_s = 0.0
    vision: list[dict] = []
    reason, message, stop = "", None, None
    try:
        chunk = _CHUNK_CYCLES
        if realtime:
            period = _robot("RobotInterface.period()", robot.period)
            # math.inf (never): the pacer takes finite bounds only, and no overrun reaches this one
            pacer = CyclePacer(period, max_overrun if math.isfinite(max_overrun) else 1e300, clock)
            chunk = max(1, int(round(_REALTIME_CHUNK_S / period)))
        last_status = (False, False)
        while True:
            tick = time.perf_counter()
            try:
                reason = _robot("TaskRunner.run (the robot's per-cycle calls)", runner.run, chunk, pacer)
            finally:
                loop_s += time.perf_counter() - tick
            if judge is not None:
                status_now = tuple(bool(c) for c in judge())
                if status_now != last_status:
                    constraint_events.append({"t": float(_robot("RobotInterface.time()", robot.time)),
                                              "step": int(runner.current_step),
                                              "constraint_1": status_now[0], "constraint_2": status_now[1]})
                    last_status = status_now
            recording.drain(runner)
            if bar is not None:
                i = runner.current_step
                bar.n = round(min(task.steps[i].start - task.steps[0].start, demo_duration), 1)
                bar.refresh()
            if reason == "need_grasp_target":
                arm, spec = runner.pending_grasp_arm, runner.pending_grasp
                tick = time.perf_counter()
                try:
                    pose = np.asarray(locator.locate(arm, spec), float)
                except MarkerNotFound as error:
                    reason, message = "marker_not_found", f"{arm} grasp at arc length {spec.arc_length:.3f} m: {error}"
                    break
                finally:
                    vision.append({"total_s": time.perf_counter() - tick,
                                   **(getattr(locator, "last_timing", None) or {})})
                axis = getattr(locator, "last_axis", None)
                grasps.append({"arm": arm, "arc_length": spec.arc_length,
                               "time": _robot("RobotInterface.time()", robot.time),
                               "position": pose[:3].tolist(),
                               # located - demonstrated grasp position: the tube's offset [m]
                               "offset": (pose[:3] - np.asarray(spec.grasp_pose, float)[:3]).tolist(),
                               "axis": None if axis is None else np.asarray(axis).tolist(),
                               "perception": getattr(locator, "name", type(locator).__name__)}
                              | ({} if runner.grasp_attempt == 0 else  # a re-grasp retry (grasp_retries)
                                 {"attempt": runner.grasp_attempt, "after": runner.last_grasp_failure}))
                runner.set_grasp_target(arm, pose)
                if pacer is not None:
                    pacer.start()  # the look was a pause, not a late cycle
                continue
            if reason in ("block_full", "cycles_done"):
                continue
            if reason == "robot_fault":  # non-finite state or an overrun, found by the C++ loop
                stop = "robot_fault"
                message = f"robot fault: {runner.message}"
            break
    except _RobotFault as fault:
        reason, stop = "robot_fault", "robot_fault"
        message = f"robot fault at t = {_fault_time(robot, runner):.3f} s: {fault.describe()}"
    except KeyboardInterrupt:
        reason, stop = "interrupted", "interrupted"
        message = f"interrupted (Ctrl-C) at t = {_fault_time(robot, runner):.3f} s"
    except BaseException:
        _stop_and_close(robot, runner, recording)
        raise
    finally:
        if bar is not None:
            bar.close()
    if stop is not None:
        problems = _stop_and_close(robot, runner, recording, close=False)
        message += "; both arms commanded to hold their poses" + ("" if not problems else
                                                                  " except: " + "; ".join(problems))
    else:
        recording.drain(runner)
    recording.stop_state_log()
    wall = time.perf_counter() - wall0
    status = [None, None] if judge is None else _final_judge(judge, stop)
    if stop is not None and judge is not None and status[0] is None:
        message += "; the judge could not be asked (no flags)"
    reached = int(sum(1 for t in runner.step_start_times if math.isfinite(t)))
    elapsed = runner.last_time - runner.start_time if runner.cycles else 0.0
    result = ExecutionResult(
        condition="", seed=None, constraint_1=status[0], constraint_2=status[1], time_s=float(elapsed),
        perturbation={}, peak_force=float(max(runner.peak_force)), reason=reason,
        message=message if message is not None else runner.message, states_reached=reached,
        states_total=len(task.steps), wall_time_s=wall, path=os.fspath(record) if record is not None else None,
        grasps=grasps, constraint_events=constraint_events, pacing=_pacing(pacer),
        timing=_timing(wall, loop_s, vision, recording.seconds), **insertion_fields(constraint_events),
        **force_fields(runner, task), **_stop_site(reason, runner, task),
        reference_offset_m=(np.asarray(runner.reference_offset).tolist() if rp.register_references
                            else None))
    if annotate is not None:
        result = annotate(result)
    if recording.writer is not None:
        steps = recording.step_array()
        from .execution_recording import write_execution_extras

        recording.writer.close(finish=lambda path: write_execution_extras(path, steps, runner, task, result))
    return result


def _final_judge(judge, stop) -> list:
    """The judge's flags at the end; after a robot fault a judge that cannot answer (the robot's
    server is gone) gives no flags (None) instead of raising."""
    try:
        return [bool(c) for c in judge()]
    except Exception:
        if stop != "robot_fault":
            raise
        return [None, None]


def _stop_site(reason: str, runner, task) -> dict:
    """ExecutionResult.stop_step / stop_state: the combined state the session stopped in (the
    experiments' failure locations), None when the plan ran to its end."""
    if reason == "done" or not task.steps:
        return {"stop_step": None, "stop_state": None}
    step = min(max(int(runner.current_step), 0), len(task.steps) - 1)
    return {"stop_step": step, "stop_state": state_name(task, step)}


def _timing(wall: float, loop_s: float, vision: list[dict], recording_s: float) -> dict:
    """ExecutionResult.timing: the session's wall time split into parts [s]."""
    vision_s = sum(v["total_s"] for v in vision)
    return {"wall_s": wall, "loop_s": loop_s, "vision_s": vision_s, "vision_per_grasp": vision,
            "recording_s": recording_s, "python_s": wall - loop_s - vision_s - recording_s}


def _stop_and_close(robot, runner, recording: _Recording, close: bool = True) -> list[str]:
    """The stop: keep every recorded cycle (drained to the writer, which also gives the last
    recorded poses), hold both arms; close the writer if `close` (an exception is about to leave
    run_plan)."""
    try:
        recording.drain(runner)
    finally:
        recording.stop_state_log()
        problems = _hold(robot, recording)
        if close and recording.writer is not None:
            recording.writer.close()
    return problems


def _fault_time(robot, runner) -> float:
    """The robot's time at a fault, or that of the last recorded cycle if it cannot tell."""
    try:
        t = float(robot.time())
    except Exception:
        return runner.last_time
    return t if math.isfinite(t) else runner.last_time
