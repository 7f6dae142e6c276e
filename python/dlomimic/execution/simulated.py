"""The simulated execution: a task plan executed autonomously in the simulator (paper Sec. III, IV-B, IV-C).

`execute(demo_or_plan, condition, seed)` builds the scene of the demonstration, perturbs the robot
base (Sec. IV-B, `dlomimic.execution.perturbation`), converts the plan (`dlomimic.extract_plan`) into the C++ `TaskPlan`
(`dlomimic.execution.task_plan.to_task_plan`) and hands it to the session loop every robot shares,
`dlomimic.run_plan` (`dlomimic.execution.session`), with the simulated robot `SimRobot` and the look-and-move
perception `VisionLocator(SimCamera(...))` (dlomimic.perception: render RGB-D from the head camera,
add seeded depth noise, detect the target ring marker, grasp at the marker with the orientation
`grasp_orientation(R_ref, n)` closest to the demonstration's grasp, Sec. IV-A-5) or
`OracleLocator(simulator)`. Success per constraint is the simulator's geometric criterion at the
end (`Simulator.constraint_status`, run_plan's judge).

What re-localises and what does not (documented choice, following the paper): every pose of the
plan is in the robot base frame of the demonstration. After the base is perturbed by
(dx, dy, dyaw), the **grasps re-localise** (the marker is measured by the head camera, which is
mounted on the robot, so the grasp pose is right in the new base frame up to the depth noise),
while the **haptic reference chunks P_i and the Idle rest poses do not**: they are replayed in the
base frame as demonstrated, i.e. off by the perturbation with respect to the testbed; the
variable admittance and the time warping have to absorb that error (the point of the paper's
experiment). The carry of a Grasp (the hand-over motion after closing) and the motion of a
Support repeat the demonstrated displacement from where the arm really is (`carry="relative"`,
default), so the tube they place keeps its demonstrated placement relative to where it was grasped
(and, as the tube starts where it lay in the demonstration, relative to the testbed);
`ControlOptions(carry="absolute")` sends them to the demonstrated end positions in the base frame instead, off by
the perturbation like the haptic references (the stricter reading of the paper's "position control
based on a reference pose"). The tracked testbed pose (noise up to 0.005 m) is recorded in
`testbed_pose` like in a demonstration but not used to shift the references.

Uncertainty from one seed (`PerturbationModel.draw`, `Perturbation.from_seed`): dx, dy ~
U(-0.01, 0.01) m, dyaw ~ U(-0.001, 0.001) rad, the testbed estimate's tracking error (uniform in a
0.005 m ball, SimRobot), Gaussian depth noise (std `depth_noise`, default 0.002 m) on every
rendered frame, or a depth sensor's model (`PerturbationModel.sensor`, `dlomimic.simulation.SENSOR_PRESETS`). The same seed gives the same perturbation in every condition.

The options come as three typed values: `PerturbationModel` (the error model),
`ControlOptions` (the controller) and `RunOptions` (perception, recording, time limit).
"""
from __future__ import annotations

import os
from dataclasses import replace
from typing import Sequence

from .._core import ParameterError, TaskPlan
from ..simulation import simulator as _sim
from ..recording.demonstration import Demonstration
from ..recording.files import check_target
from .options import CARRY_MODES, CONDITIONS, PASSIVITY_MODES, ControlOptions, RunOptions, with_passivity
from ..perception import GRASP_OFFSET, OracleLocator, VisionLocator
from .perturbation import ERROR_DIRECTIONS, Perturbation, PerturbationModel
from .result import ExecutionResult
from .hooks import SessionHook
from .session import SessionOptions, run_plan
from .task_plan import to_task_plan

__all__ = ["execute", "ExecutionResult", "Perturbation", "PerturbationModel", "ControlOptions", "RunOptions",
           "CONDITIONS", "ERROR_DIRECTIONS", "CARRY_MODES", "PASSIVITY_MODES", "GRASP_OFFSET", "with_passivity",
           "to_task_plan"]


def _scene_of(plan, scene):
    """The execution's SceneParams: `scene` if given, else the plan's own (the demonstration's),
    else the default scene (a hand-built TaskPlan)."""
    if scene is not None:
        return scene if isinstance(scene, _sim.SceneParams) else _sim.SceneParams.from_dict(dict(scene))
    if getattr(plan, "scene", None):
        return _sim.SceneParams.from_dict(plan.scene)
    return _sim.SceneParams()


def _option(name: str, value, kind):
    if value is None:
        return kind()
    if not isinstance(value, kind):
        raise ParameterError(f"execute: {name} must be a dlomimic.{kind.__name__}, got {type(value).__name__}")
    return value


def execute(demo_or_plan, condition: str = "normal", seed: int = 0, *,
            perturbation: PerturbationModel | None = None, control: ControlOptions | None = None,
            run: RunOptions | None = None, scene=None, hooks: Sequence[SessionHook] = ()) -> ExecutionResult:
    """Executes a plan autonomously in the simulator: builds and perturbs the scene, then
    `run_plan(task, SimRobot, VisionLocator(SimCamera) | OracleLocator, judge=constraint_status)`.

    demo_or_plan: a Demonstration, a path to one, a `dlomimic.Plan` (`extract_plan(demo)`, edited
        or not: it carries the whole task and its scene) or a hand-built `dlomimic.core.TaskPlan`
        (with `scene`, default SceneParams()).
    condition: "zero" | "normal" | "high" (Table I).
    seed: the perturbation's seed (`perturbation.draw(seed)`).
    perturbation: the error model (`PerturbationModel()`: the paper's Sec. IV-B; `enabled=False`
        runs the demonstration's base pose without noise).
    control: the controller (`ControlOptions()`: Table I's parameters for `condition`, the
        paper's time warp, relative carry, no replay).
    run: perception, recording and time limit (`RunOptions()`: vision, not recorded). A recording is written under a temporary name and renamed when complete; an
        existing file is refused at once unless `run.overwrite`.
    scene: SceneParams (or its dict) instead of the plan's (the demonstration's) scene.
    hooks: `dlomimic.execution.session.SessionHook` observers of the session (e.g. the command line's
        progress bar), before the simulated execution's own.
    """
    from ..plan import Plan, extract_plan

    perturbation = _option("perturbation", perturbation, PerturbationModel)
    control = _option("control", control, ControlOptions)
    run = _option("run", run, RunOptions)
    if condition not in CONDITIONS:
        raise ParameterError(f"condition must be one of {', '.join(CONDITIONS)}; got {condition!r}")
    if run.record is not None:
        check_target(run.record, run.overwrite)  # at once, not after the set-up
    if isinstance(demo_or_plan, (str, os.PathLike)):
        demo_or_plan = Demonstration.load(demo_or_plan)
    if isinstance(demo_or_plan, Demonstration):
        plan = extract_plan(demo_or_plan)
    elif isinstance(demo_or_plan, Plan):
        plan = demo_or_plan
    elif isinstance(demo_or_plan, TaskPlan):
        plan = None
    else:
        raise ParameterError(f"execute: expected a Demonstration, a path, a Plan or a TaskPlan, got "
                             f"{type(demo_or_plan).__name__}")
    task = to_task_plan(plan) if plan is not None else demo_or_plan
    task.validate()
    scene_params = _scene_of(plan, scene)
    drawn = perturbation.draw(seed)

    simulator = _sim.Simulator(scene_params)
    simulator.set_base_offset(drawn.dx, drawn.dy, drawn.dyaw)
    simulator.reset()
    rp = control.runner_params_for(condition)
    demo_duration = task.steps[-1].end - task.steps[0].start
    rp.timeout = run.timeout if run.timeout is not None else 2.5 * demo_duration + 60.0
    rp.block_capacity = 2000
    robot = _sim.SimRobot(simulator, testbed_noise=drawn.tracking_error, seed=drawn.seed)
    if run.perception == "oracle":
        locator = OracleLocator(simulator)
    else:
        locator = VisionLocator(drawn.head_camera(simulator), simulator.params.markers, tube_radius=simulator.params.tube_radius,
                                axis=run.vision_axis,
                                marker_width=simulator.params.marker_width if run.vision_axis == "tube" else None)

    hooks = [*hooks, _Annotation(condition, seed, drawn, robot, simulator)]
    # recorded with every cycle: the true (perturbed) base pose in the world
    options = SessionOptions(record=run.record, overwrite=run.overwrite, base_pose=simulator.base_pose())
    return run_plan(task, robot, locator, params=rp, options=options, judge=simulator.constraint_status,
                    scene=scene_params, hooks=hooks)


class _Annotation(SessionHook):
    """The simulated execution's fields of its result: condition, seed, perturbation, and the
    simulated robot's split of the loop's time."""

    def __init__(self, condition: str, seed: int, drawn: Perturbation, robot, simulator):
        self.condition, self.seed, self.drawn = condition, int(seed), drawn
        self.robot, self.simulator = robot, simulator

    def result(self, result: ExecutionResult) -> ExecutionResult:
        timing = dict(result.timing, **_simulation_timing(self.robot, self.simulator, result.timing["loop_s"]))
        return replace(result, condition=self.condition, seed=self.seed, perturbation=self.drawn.to_dict(),
                       timing=timing)


def _simulation_timing(robot, simulator, loop_s: float) -> dict:
    """The simulated robot's share of ExecutionResult.timing [s]: the C++ loop split into control
    (Cartesian control, IK), physics (Simulator.step), sense and runner (the task runner's
    primitives and recording block), with the mean contacts, constraint rows and solver iterations
    per step and, if enabled (sim.enable_stage_timers), MuJoCo's stage timers."""
    profile, stats = robot.profile(), simulator.step_stats
    steps = max(1, stats["steps"])
    timing = {
        "control_s": profile["control_s"], "physics_s": profile["physics_s"], "sense_s": profile["sense_s"],
        "runner_s": loop_s - profile["control_s"] - profile["physics_s"] - profile["sense_s"],
        "cycles": profile["cycles"], "contacts_mean": stats["contacts"] / steps,
        "constraint_rows_mean": stats["constraint_rows"] / steps,
        "solver_iterations_mean": stats["solver_iterations"] / steps,
    }
    stages = {name: seconds for name, (seconds, calls) in simulator.stage_timers().items() if calls}
    if stages:
        timing["mujoco_stages_s"] = stages
    return timing
