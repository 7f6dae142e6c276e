"""One session loop for any robot: ``run_plan(plan, robot, locator) -> ExecutionResult``.

`run_plan` drives a plan on a `dlomimic.RobotInterface` (the simulator's `SimRobot`, a C++
hardware backend, or a Python subclass wrapping a vendor SDK) through the C++ `TaskRunner` (1 kHz
loop, GIL released while it runs C++ code). A `Plan` from `extract_plan(demo)` carries the whole
demonstrated task and its scene; a hand-built `TaskPlan` needs `scene=`. From the scene come the
facts a session needs and no default may guess: the tube's diameter (the grip check) and the base
pose (the frame of the plan's poses, recorded). It handles:

- the look-and-move pauses: at the start of every Grasp the runner returns and the `locator`
  (dlomimic.perception) gives the grasp pose, or raises MarkerNotFound (`RunReason.marker_not_found`);
- the recording (`SessionOptions.record`) in the demonstration schema, with the execution's extras
  (`dlomimic.recording.execution`: the combined state of every sample, the result, the haptic
  primitives' logs); what a robot records beyond its streams comes through a `SessionHook` (the
  simulator's state at 25 Hz for `dlomimic.simulation.render`: `dlomimic.recording.state.SimulatorStateLog`);
- an optional task judge, `judge() -> (bool, bool)` (the simulator's `constraint_status`), checked
  between chunks of cycles (every 2 s of robot time; every 50 ms with `realtime`) and at the end;
- the hooks (`SessionHook`: a progress bar, the simulator's state log, a simulated execution's
  fields) and the result, whose `reason` is a `dlomimic.RunReason`;
- real-time pacing (`SessionOptions.realtime`): every cycle is paced to the wall clock at `robot.period()`
  (C++ CyclePacer); `result.pacing` gives cycles, deadline overruns, max and p99 cycle time;
- where the wall time went, in `result.timing` (every run): the C++ loop, vision per grasp, the
  recording and the rest (`dlomimic.execute` adds the simulated robot's split of the loop);
- fault containment: on an exception raised by the robot's methods, a non-finite state (pose,
  wrench, gripper opening or command), an overrun longer than `SessionOptions.max_overrun` (realtime only) or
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
import json
import math
import os
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .._core import (CyclePacer, PacerClock, ParameterError, RobotError, RunReason, TaskPlan, TaskRunner,
                     TaskRunnerParams)
from .forces import force_fields, state_name
from .insertions import insertion_fields
from .hooks import SessionHook
from .overrun_policy import DEFAULT_MAX_OVERRUN
from .result import ExecutionResult
from ..perception import MarkerNotFound

__all__ = ["SessionOptions", "run_plan", "DEFAULT_MAX_OVERRUN"]

ARMS = ("left", "right")
#: Cycles per `TaskRunner.run` call: the judge and the progress bar are updated between calls;
#: realtime uses short chunks so that Ctrl-C stops the robot within 50 ms.
_CHUNK_CYCLES = 2000
_REALTIME_CHUNK_S = 0.05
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
    from ..plan import Plan

    if isinstance(plan, Plan):
        from .task_plan import to_task_plan

        return to_task_plan(plan)
    raise ParameterError(f"run_plan: plan must be a dlomimic.core.TaskPlan or a dlomimic.Plan, got {type(plan).__name__}")


@dataclass(frozen=True)
class SessionOptions:
    """How `run_plan` carries a session out and what it keeps (the defaults: as fast as the robot
    steps, not recorded, the runner's own time limit)."""

    #: HDF5 file for the session in the demonstration schema (written under a temporary name,
    #: renamed when complete); None: not recorded
    record: str | os.PathLike | None = None
    #: replace an existing `record` file (refused otherwise, before anything runs)
    overwrite: bool = False
    #: pace every cycle to the wall clock at `robot.period()` (C++ CyclePacer)
    realtime: bool = False
    #: with `realtime`: the longest deadline overrun that does not end the session [s] (math.inf:
    #: none ends it); None: the robot's policy (`dlomimic.execution.overrun_policy`: a robot in lockstep,
    #: `robot.lockstep`, may wait; any other gets DEFAULT_MAX_OVERRUN)
    max_overrun: float | None = None
    #: robot-time limit [s]; None: `params.timeout`
    timeout: float | None = None
    #: (7,) the robot base pose in the world, recorded with every cycle (`base_pose`); None: the
    #: scene's (base_x, base_y, base_yaw), where the demonstration stood
    base_pose: Sequence[float] | None = None
    #: with `realtime`: the pacer's clock (a `dlomimic.core.ManualPacerClock`: deterministic pacing in
    #: tests); None: the steady wall clock
    clock: PacerClock | None = None

    def __post_init__(self) -> None:
        if self.record is not None and not isinstance(self.record, (str, os.PathLike)):
            raise ParameterError(f"SessionOptions.record must be a path or None, got {type(self.record).__name__}")
        for name in ("overwrite", "realtime"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"SessionOptions.{name} must be True or False, got {getattr(self, name)!r}")
        if self.max_overrun is not None and not (
                isinstance(self.max_overrun, (int, float)) and not isinstance(self.max_overrun, bool)
                and not math.isnan(self.max_overrun) and self.max_overrun >= 0):
            raise ParameterError(f"SessionOptions.max_overrun must be >= 0 s (math.inf: never) or None, "
                                 f"got {self.max_overrun!r}")
        if self.timeout is not None and not (isinstance(self.timeout, (int, float)) and math.isfinite(self.timeout)
                                             and self.timeout > 0):
            raise ParameterError(f"SessionOptions.timeout must be a finite number of seconds > 0 or None, "
                                 f"got {self.timeout!r}")
        if self.clock is not None and not (self.realtime and isinstance(self.clock, PacerClock)):
            raise ParameterError(f"SessionOptions.clock must be a dlomimic.core.PacerClock, with realtime=True; got "
                                 f"{type(self.clock).__name__} with realtime={self.realtime!r}")
        if self.base_pose is not None:
            pose = np.asarray(self.base_pose, float)
            if pose.shape != (7,) or not np.all(np.isfinite(pose)):
                raise ParameterError(f"SessionOptions.base_pose must be a finite (7,) pose, got {self.base_pose!r}")
            object.__setattr__(self, "base_pose", pose)


def _scene_of(plan, scene) -> tuple[str, dict]:
    """The session's scene as JSON text (for the recording) and as a dict: `scene` (a mapping, JSON
    text or an object with to_dict(), e.g. SceneParams), else the Plan's own; a TaskPlan without
    `scene` is refused."""
    if scene is None:
        scene = getattr(plan, "scene", None) or None
    if scene is None:
        raise ParameterError("run_plan: a TaskPlan carries no scene: pass scene= (the demonstration's scene, "
                             "Demonstration.scene: tube_radius for the grip check, base_x, base_y, base_yaw)")
    if hasattr(scene, "to_dict"):
        scene = scene.to_dict()
    text = scene if isinstance(scene, str) else json.dumps(dict(scene), sort_keys=True)
    try:
        parsed = json.loads(text)
    except ValueError as error:
        raise ParameterError(f"run_plan: scene is not valid JSON: {error}") from None
    for key in ("tube_radius", "base_x", "base_y", "base_yaw"):
        value = parsed.get(key) if isinstance(parsed, dict) else None
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)):
            raise ParameterError(f"run_plan: the scene has no finite {key!r} (tube_radius: the grip check's tube "
                                 f"diameter; base_x, base_y, base_yaw: the frame of the plan's poses)")
    return text, parsed


def _session_params(params: TaskRunnerParams | None, options: SessionOptions, scene: dict) -> TaskRunnerParams:
    """The runner's parameters of a session: `params` (copied) with the scene's facts: the grip
    check's tube diameter and the recorded base pose."""
    rp = copy.copy(params) if params is not None else TaskRunnerParams()
    if options.timeout is not None:
        rp.timeout = options.timeout
    grip = copy.copy(rp.grip_check)
    grip.tube_diameter = 2.0 * float(scene["tube_radius"])
    rp.grip_check = grip
    if options.base_pose is not None:
        rp.base_pose = options.base_pose
    else:
        yaw = float(scene["base_yaw"])
        rp.base_pose = np.array([scene["base_x"], scene["base_y"], 0.0, math.cos(yaw / 2), 0.0, 0.0,
                                 math.sin(yaw / 2)], float)
    return rp


class _Recording:
    """The drained recording blocks: the writer (if recording), the step index per sample and the
    last finite pose per arm (the hold pose of a non-finite state). Each hook sees every block
    written."""

    def __init__(self, record, scene: str, overwrite: bool, hooks: Sequence[SessionHook]):
        self.writer = None
        self.hooks = hooks
        if record is not None:
            from ..recording.writer import DemonstrationWriter

            extra = {}
            for hook in hooks:
                extra.update(hook.recording_started(_CHUNK_CYCLES))
            self.writer = DemonstrationWriter(record, scene, overwrite=overwrite, **extra)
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
            for hook in self.hooks:
                hook.block_written(self.writer)
        runner.clear_block()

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
             options: SessionOptions | None = None, judge: Callable[[], Sequence[bool]] | None = None,
             scene: Mapping[str, Any] | str | None = None, hooks: Sequence[SessionHook] = ()) -> ExecutionResult:
    """Runs `plan` on `robot` to the end (or to the first failure) and returns the result.

    plan: a `dlomimic.Plan` (`extract_plan(demo)`: every part of the demonstrated task, and its
        scene) or a hand-built `dlomimic.core.TaskPlan` (then `scene` is required).
    robot: a `dlomimic.RobotInterface` (C++ backend or Python subclass); its poses are in its base
        frame, and so are the plan's and the locator's.
    locator: ``locate(arm, grasp_spec) -> (7,)`` (dlomimic.perception.VisionLocator / OracleLocator).
    params: TaskRunnerParams (copied; default TaskRunnerParams()). Its grip check's tube diameter
        and its base pose are the scene's (`SessionOptions.base_pose` overrides the latter).
    options: SessionOptions: recording, real-time pacing (its clock and the overrun policy), time
        limit, base pose.
    judge: optional task judge ``judge() -> (bool, bool)`` (e.g. `Simulator.constraint_status`).
    scene: the scene the plan was demonstrated in (a mapping, JSON text or SceneParams;
        default: `plan.scene`): the tube radius, the base pose, stored in the recording.
    hooks: SessionHook observers (a progress bar, ...), after the robot's own
        (`robot.session_hooks()` if it has one: the simulated robot's state log).
    """
    options = options if options is not None else SessionOptions()
    if not isinstance(options, SessionOptions):
        raise ParameterError(f"run_plan: options must be a dlomimic.execution.session.SessionOptions, got "
                             f"{type(options).__name__}")
    task = _as_task_plan(plan)
    scene_text, scene_fields = _scene_of(plan, scene)
    if not callable(getattr(locator, "locate", None)):
        raise ParameterError(f"run_plan: locator must have a locate(arm, grasp_spec) method, got "
                             f"{type(locator).__name__}")
    if judge is not None and not callable(judge):
        raise ParameterError(f"run_plan: judge must be callable, got {type(judge).__name__}")
    # A robot may bring hooks of its own (the simulated robot: its state log); the loop asks, it
    # does not know which robot it drives.
    own = getattr(robot, "session_hooks", None)
    hooks = (tuple(own()) if callable(own) else ()) + tuple(hooks)
    for hook in hooks:
        if not isinstance(hook, SessionHook):
            raise ParameterError(f"run_plan: every hook must be a dlomimic.execution.session.SessionHook, got "
                                 f"{type(hook).__name__}")
    rp = _session_params(params, options, scene_fields)
    max_overrun = options.max_overrun
    if max_overrun is None:
        from .overrun_policy import max_overrun_for

        max_overrun = max_overrun_for(robot)
    runner = TaskRunner(robot, task, rp)
    recording = _Recording(options.record, scene_text, options.overwrite, hooks)
    grasps: list[dict] = []
    constraint_events: list[dict] = []
    pacer = None
    demo_duration = task.steps[-1].end - task.steps[0].start
    wall0 = time.perf_counter()
    loop_s = 0.0
    vision: list[dict] = []
    reason, message, stop = None, None, None
    try:
        chunk = _CHUNK_CYCLES
        if options.realtime:
            period = _robot("RobotInterface.period()", robot.period)
            # math.inf (never): the pacer takes finite bounds only, and no overrun reaches this one
            pacer = CyclePacer(period, max_overrun if math.isfinite(max_overrun) else 1e300, options.clock)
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
            if hooks:
                at = task.steps[min(runner.current_step, len(task.steps) - 1)].start - task.steps[0].start
                for hook in hooks:
                    hook.chunk_done(at, demo_duration)
            if reason == RunReason.need_grasp_target:
                arm, spec = runner.pending_grasp_arm, runner.pending_grasp
                tick = time.perf_counter()
                try:
                    pose = np.asarray(locator.locate(arm, spec), float)
                except MarkerNotFound as error:
                    reason = RunReason.marker_not_found
                    message = f"{arm} grasp at arc length {spec.arc_length:.3f} m: {error}"
                    break
                finally:
                    vision.append({"total_s": time.perf_counter() - tick,
                                   **(getattr(locator, "last_timing", None) or {})})
                grasps.append(_grasp_record(arm, spec, pose, locator, runner, robot))
                runner.set_grasp_target(arm, pose)
                if pacer is not None:
                    pacer.start()  # the look was a pause, not a late cycle
                continue
            if reason in (RunReason.block_full, RunReason.cycles_done):
                continue
            if reason == RunReason.robot_fault:  # non-finite state or an overrun, found by the C++ loop
                stop = reason
                message = f"robot fault: {runner.message}"
            break
    except _RobotFault as fault:
        reason = stop = RunReason.robot_fault
        message = f"robot fault at t = {_fault_time(robot, runner):.3f} s: {fault.describe()}"
    except KeyboardInterrupt:
        reason = stop = RunReason.interrupted
        message = f"interrupted (Ctrl-C) at t = {_fault_time(robot, runner):.3f} s"
    except BaseException:
        try:
            _stop_and_close(robot, runner, recording)
        finally:
            _end(hooks)
        raise
    if stop is not None:
        problems = _stop_and_close(robot, runner, recording, close=False)
        message += "; both arms commanded to hold their poses" + ("" if not problems else
                                                                  " except: " + "; ".join(problems))
    else:
        recording.drain(runner)
    _end(hooks)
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
        states_total=len(task.steps), wall_time_s=wall,
        path=os.fspath(options.record) if options.record is not None else None,
        grasps=grasps, constraint_events=constraint_events, pacing=_pacing(pacer),
        timing=_timing(wall, loop_s, vision, recording.seconds), **insertion_fields(constraint_events),
        **force_fields(runner, task), **_stop_site(reason, runner, task),
        reference_offset_m=(np.asarray(runner.reference_offset).tolist() if rp.register_references
                            else None))
    for hook in hooks:
        result = hook.result(result)
    if recording.writer is not None:
        steps = recording.step_array()
        from ..recording.execution import write_execution_extras

        recording.writer.close(finish=lambda path: write_execution_extras(path, steps, runner, task, result))
    return result


def _final_judge(judge, stop) -> list:
    """The judge's flags at the end; after a robot fault a judge that cannot answer (the robot's
    server is gone) gives no flags (None) instead of raising."""
    try:
        return [bool(c) for c in judge()]
    except Exception:
        if stop != RunReason.robot_fault:
            raise
        return [None, None]


def _grasp_record(arm: str, spec, pose: np.ndarray, locator, runner, robot) -> dict:
    """ExecutionResult.grasps' entry of one look: where the locator put the grasp."""
    axis = getattr(locator, "last_axis", None)
    return ({"arm": arm, "arc_length": spec.arc_length, "time": _robot("RobotInterface.time()", robot.time),
             "position": pose[:3].tolist(),
             # located - demonstrated grasp position: the tube's offset [m]
             "offset": (pose[:3] - np.asarray(spec.grasp_pose, float)[:3]).tolist(),
             "axis": None if axis is None else np.asarray(axis).tolist(),
             "perception": getattr(locator, "name", type(locator).__name__)}
            | ({} if runner.grasp_attempt == 0 else  # a re-grasp retry (grasp_retries)
               {"attempt": runner.grasp_attempt, "after": runner.last_grasp_failure}))


def _end(hooks: Sequence[SessionHook]) -> None:
    for hook in hooks:
        hook.session_ended()


def _stop_site(reason: str, runner, task) -> dict:
    """ExecutionResult.stop_step / stop_state: the combined state the session stopped in (the
    experiments' failure locations), None when the plan ran to its end."""
    if reason == RunReason.done or not task.steps:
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
