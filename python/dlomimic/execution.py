"""Autonomous execution of a task plan in the simulator (paper Sec. III, IV-B, IV-C).

`execute(demo_or_plan, condition, seed)` builds the scene of the demonstration, perturbs the robot
base (Sec. IV-B), converts the plan (`dlomimic.extract_plan`) into the C++ `TaskPlan`
(`dlomimic.task_plan.to_task_plan`) and hands it to the session loop every robot shares,
`dlomimic.run_plan` (session.py), with the simulated robot `SimRobot` and the look-and-move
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
`carry="absolute"` sends them to the demonstrated end positions in the base frame instead, off by
the perturbation like the haptic references (the stricter reading of the paper's "position control
based on a reference pose"). The tracked testbed pose (noise up to 0.005 m) is recorded in
`testbed_pose` like in a demonstration but not used to shift the references.

Uncertainty from one seed (`Perturbation.from_seed`): dx, dy ~ U(-0.01, 0.01) m,
dyaw ~ U(-0.001, 0.001) rad, the testbed estimate's tracking error (uniform in a 0.005 m ball,
SimRobot), Gaussian depth noise (std `depth_noise`, default 0.002 m) on every rendered frame. The
same seed gives the same perturbation in every condition.
"""
from __future__ import annotations

import copy
import json
import math
import os
from dataclasses import asdict, dataclass, replace

import numpy as np

from ._core import AdmittanceParams, ParameterError, TaskPlan, TaskRunnerParams, TimeWarp
from . import sim as _sim
from .demonstration import Demonstration, check_target
from .perception import GRASP_OFFSET, OracleLocator, VisionLocator
from .session import ExecutionResult, run_plan
from .task_plan import to_task_plan

__all__ = ["Perturbation", "ExecutionResult", "CONDITIONS", "ERROR_DIRECTIONS", "CARRY_MODES", "GRASP_OFFSET",
           "execute", "to_task_plan"]

#: The admittance conditions of Table I.
CONDITIONS = ("zero", "normal", "high")
#: Sec. IV-B: "The accuracy of positioning is +-0.01 m for the position and +-0.001 rad for the
#: orientation. Furthermore, the tracking system has a variance of +-0.005 m."
BASE_POSITION_ERROR = 0.01  # [m]
BASE_YAW_ERROR = 0.001  # [rad]
#: Shapes of the base position error (`Perturbation.from_seed`); "box" is the paper's.
ERROR_DIRECTIONS = ("box", "radial", "x", "y")
#: Where a Grasp's carry and a moving Support go (`execute(carry=...)`, TaskRunnerParams.absolute_carry).
CARRY_MODES = ("relative", "absolute")
#: `AdmittanceParams.passivity`: the paper's law, or the energy tank (docs/control.md).
PASSIVITY_MODES = ("off", "tank")
TRACKING_ERROR = 0.005  # [m]
#: Depth noise std of the head camera [m] (Kinect-like at ~1 m; the paper gives no figure).
DEPTH_NOISE = 0.002


@dataclass(frozen=True)
class Perturbation:
    """The uncertainty of one execution, all drawn from `seed`."""

    seed: int
    dx: float  #: base offset along world x [m]
    dy: float  #: base offset along world y [m]
    dyaw: float  #: base yaw offset [rad]
    tracking_error: float  #: bound of the testbed estimate error [m]
    depth_noise: float  #: std of the depth noise [m]

    @classmethod
    def from_seed(cls, seed: int, *, base_error: float | None = BASE_POSITION_ERROR,
                  yaw_error: float = BASE_YAW_ERROR, tracking_error: float = TRACKING_ERROR,
                  depth_noise: float = DEPTH_NOISE, direction: str = "box") -> "Perturbation":
        """The base offset (dx, dy) of bound `base_error` r, shaped by `direction` (ERROR_DIRECTIONS):

        - "box" (Sec. IV-B, the default): dx, dy ~ U(-r, r) independently;
        - "radial": |(dx, dy)| = r exactly, heading ~ U(0, 2 pi) (a robustness study's magnitude axis);
        - "x": dx = +-r, dy = 0: across the walls of the constraints (their gap is along x);
        - "y": dy = +-r, dx = 0: along the tube, parallel to the walls;

        and dyaw ~ U(-yaw_error, yaw_error). The draws for "box" and dyaw come first from the seed's
        stream, so every direction sees the same dyaw and "box" is unchanged by the option."""
        base_error = BASE_POSITION_ERROR if base_error is None else base_error
        for name, value in (("base_error", base_error), ("yaw_error", yaw_error),
                            ("tracking_error", tracking_error), ("depth_noise", depth_noise)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"Perturbation.{name} must be finite and >= 0, got {value!r}")
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        if direction not in ERROR_DIRECTIONS:
            raise ParameterError(
                f"Perturbation.direction must be one of {', '.join(ERROR_DIRECTIONS)}; got {direction!r}")
        rng = np.random.default_rng(int(seed))
        dx, dy = rng.uniform(-base_error, base_error, size=2)
        dyaw = rng.uniform(-yaw_error, yaw_error)
        if direction == "radial":
            heading = rng.uniform(0.0, 2.0 * math.pi)
            dx, dy = base_error * math.cos(heading), base_error * math.sin(heading)
        elif direction in ("x", "y"):
            signed = base_error if rng.uniform() < 0.5 else -base_error
            dx, dy = (signed, 0.0) if direction == "x" else (0.0, signed)
        return cls(int(seed), float(dx), float(dy), float(dyaw), float(tracking_error), float(depth_noise))

    @classmethod
    def none(cls, seed: int = 0) -> "Perturbation":
        """No base offset, no tracking error, no depth noise."""
        return cls(int(seed), 0.0, 0.0, 0.0, 0.0, 0.0)


# ---- execution ----------------------------------------------------------------------------------
def _scene_of(demo: Demonstration | None, scene):
    if scene is not None:
        return scene if isinstance(scene, _sim.SceneParams) else _sim.SceneParams.from_dict(dict(scene))
    if demo is not None and demo.scene:
        return _sim.SceneParams.from_dict(demo.scene)
    return _sim.SceneParams()


def execute(demo_or_plan, condition: str = "normal", seed: int = 0, *, params: AdmittanceParams | None = None,
            time_warp: TimeWarp | None = None, perturb: bool = True, base_error: float | None = None,
            error_direction: str = "box", carry: str = "relative", depth_noise: float = DEPTH_NOISE, scene=None, record: str | os.PathLike | None = None,
            timeout: float | None = None, progress: bool = False, replay: bool = False,
            runner_params=None, perception: str = "vision", overwrite: bool = False,
            passivity: str | None = None) -> ExecutionResult:
    """Executes a plan autonomously in the simulator: builds and perturbs the scene, then
    `run_plan(task, SimRobot, VisionLocator(SimCamera) | OracleLocator, judge=constraint_status)`.

    demo_or_plan: a Demonstration, a path to one, a `dlomimic.plan.Plan` or a hand-built
        `dlomimic.TaskPlan` (for the last two pass `scene`, default SceneParams()).
    condition: "zero" | "normal" | "high" (Table I); `params` overrides the admittance parameters
        and `time_warp` eq. (4) (defaults: the paper's 1.2, 0.2, 10).
    seed: the perturbation (Perturbation.from_seed); perturb=False runs the demonstration's base
        pose without noise. base_error: bound of the base position error [m] (default 0.01);
        error_direction: its shape, "box" (the paper's, default), "radial", "x" or "y"
        (`Perturbation.from_seed`).
    carry: where a Grasp's carry and a moving Support go (TaskRunnerParams.absolute_carry):
        "relative" (default) repeats the demonstrated displacement from where the arm really is,
        "absolute" goes to the demonstrated end position in the base frame (off by the base error).
    record: path of an HDF5 file for the execution in the demonstration schema (+ /execution/step,
        /primitives/<i:04d> haptic logs, sim attrs constraint_1/2); written under a temporary name
        and renamed when complete; an existing file is refused unless `overwrite`.
    timeout: robot-time limit [s] (default: 2.5 x the demonstration + 60 s).
    replay: the baseline of a pure position replay: each Manipulate commands its demonstrated
        poses at the demonstrated speed, ignoring the wrench (TaskRunnerParams.replay).
    runner_params: TaskRunnerParams to start from (copied; the fields above override it).
    perception: "vision" (the paper's look-and-move with the head camera, default) or "oracle"
        (the simulator's true marker pose: perfect perception, `OracleLocator`).
    passivity: "off" | "tank" replaces the admittance's `AdmittanceParams.passivity` (tank: the
        energy tank of docs/control.md with its default sizes); None keeps the params' own.
    """
    from .plan import Plan, extract_plan

    if condition not in CONDITIONS:
        raise ParameterError(f"condition must be one of {', '.join(CONDITIONS)}; got {condition!r}")
    if perception not in ("vision", "oracle"):
        raise ParameterError(f"perception must be 'vision' or 'oracle'; got {perception!r}")
    if passivity is not None and passivity not in PASSIVITY_MODES:
        raise ParameterError(f"passivity must be one of {', '.join(PASSIVITY_MODES)}; got {passivity!r}")
    if carry not in CARRY_MODES:
        raise ParameterError(f"carry must be one of {', '.join(CARRY_MODES)}; got {carry!r}")
    if record is not None:
        check_target(record, overwrite)  # at once, not after the set-up
    demo = None
    if isinstance(demo_or_plan, (str, os.PathLike)):
        demo = Demonstration.load(demo_or_plan)
        plan = extract_plan(demo)
    elif isinstance(demo_or_plan, Demonstration):
        demo = demo_or_plan
        plan = extract_plan(demo)
    elif isinstance(demo_or_plan, Plan):
        plan = demo_or_plan
    elif isinstance(demo_or_plan, TaskPlan):
        plan = None
    else:
        raise ParameterError(f"execute: expected a Demonstration, a path or a Plan, got "
                             f"{type(demo_or_plan).__name__}")
    task = to_task_plan(plan, demo) if plan is not None else demo_or_plan
    task.validate()
    scene_params = _scene_of(demo, scene)
    perturbation = (Perturbation.from_seed(seed, base_error=base_error, depth_noise=depth_noise,
                                           direction=error_direction) if perturb
                    else Perturbation.none(seed))

    simulator = _sim.Simulator(scene_params)
    simulator.set_base_offset(perturbation.dx, perturbation.dy, perturbation.dyaw)
    simulator.reset()
    rp = copy.copy(runner_params) if runner_params is not None else TaskRunnerParams()
    rp.admittance = with_passivity(params if params is not None else AdmittanceParams.paper(condition),
                                   passivity)
    if time_warp is not None:
        rp.delta_tau, rp.delta_tau_min, rp.p_tau = time_warp.delta_tau, time_warp.delta_tau_min, time_warp.p_tau
    demo_duration = task.steps[-1].end - task.steps[0].start
    rp.timeout = timeout if timeout is not None else 2.5 * demo_duration + 60.0
    rp.block_capacity = 2000
    rp.replay = bool(replay)
    rp.absolute_carry = carry == "absolute"
    rp.base_pose = simulator.base_pose()  # recorded: the true base pose in the world
    rp.grip_check.tube_diameter = 2.0 * scene_params.tube_radius
    robot = _sim.SimRobot(simulator, testbed_noise=perturbation.tracking_error, seed=perturbation.seed)
    if perception == "oracle":
        locator = OracleLocator(simulator)
    else:
        camera = _sim.SimCamera(simulator, scene_params.camera_width, scene_params.camera_height,
                                depth_noise=perturbation.depth_noise, seed=perturbation.seed)
        locator = VisionLocator(camera, simulator.params.markers, tube_radius=simulator.params.tube_radius)

    def annotate(result: ExecutionResult) -> ExecutionResult:
        timing = dict(result.timing, **_simulation_timing(robot, simulator, result.timing["loop_s"]))
        return replace(result, condition=condition, seed=int(seed), perturbation=asdict(perturbation), timing=timing)

    return run_plan(task, robot, locator, params=rp, record=record, progress=progress,
                    judge=simulator.constraint_status, scene=json.dumps(scene_params.to_dict(), sort_keys=True),
                    progress_label=f"execute {condition}", annotate=annotate, overwrite=overwrite)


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


def with_passivity(params: AdmittanceParams, passivity: str | None) -> AdmittanceParams:
    """params with `passivity` ("off" | "tank", the tank at its default sizes); None: params itself."""
    if passivity is None or passivity == params.passivity:
        return params
    fields = {name: getattr(params, name) for name in
              ("m", "d", "k", "p_m", "p_d", "p_k", "k_min", "d_min", "M_o", "D_o", "K_o", "form")}
    return AdmittanceParams(**fields, passivity=passivity)
