"""Autonomous execution of a task plan in the simulator (paper Sec. III, IV-B, IV-C).

`execute(demo_or_plan, condition, seed)` builds the scene of the demonstration, perturbs the robot
base (Sec. IV-B), converts the plan (`dlomimic.extract_plan`) into the C++ `TaskPlan`, and runs
the C++ `TaskRunner` (`dlomimic.sim.SimExecution`: 1 kHz loop, GIL released) which pauses at the
start of every Grasp for the look-and-move vision done here: render RGB-D from the head camera,
add seeded depth noise, detect the target ring marker (`dlomimic.vision.detect_marker`), and
grasp at the marker with the orientation `grasp_orientation(R_ref, n)` closest to the
demonstration's grasp (Sec. IV-A-5). Success per constraint is the simulator's geometric
criterion at the end (`Simulator.constraint_status`).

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

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ._core import AdmittanceParams, ParameterError, TimeWarp, grasp_orientation
from . import sim as _sim
from ._core import sim as _csim
from .demonstration import Demonstration, DemonstrationWriter
from .insertions import insertion_fields
from .vision import MarkerNotFound, detect_marker, pose_matrix

__all__ = ["Perturbation", "ExecutionResult", "CONDITIONS", "ERROR_DIRECTIONS", "CARRY_MODES", "execute", "to_task_plan",
           "locate_grasp", "locate_grasp_oracle", "add_parser"]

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
TRACKING_ERROR = 0.005  # [m]
#: Depth noise std of the head camera [m] (Kinect-like at ~1 m; the paper gives no figure).
DEPTH_NOISE = 0.002
#: Distance of the end-effector point behind the tube axis at a grasp, along -approach [m].
GRASP_OFFSET = 0.02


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


@dataclass
class ExecutionResult:
    """Outcome of one execution."""

    condition: str
    seed: int
    constraint_1: bool  #: the tube passes through constraint 1 at the end
    constraint_2: bool  #: ... through constraint 2
    time_s: float  #: execution time (robot time from the first to the last cycle) [s]
    perturbation: dict  #: Perturbation as a dict
    peak_force: float  #: max |f| measured during Manipulate, both arms [N]
    reason: str  #: why the runner stopped: "done", "grasp_failed", "timeout", ...
    message: str  #: the runner's message ("plan done", or what went wrong)
    states_reached: int  #: combined states entered (of states_total)
    states_total: int
    wall_time_s: float  #: wall-clock time of the execution [s]
    path: str | None = None  #: the recorded execution (demonstration schema), if recorded
    grasps: list = field(default_factory=list)  #: per grasp: arm, arc length, detected position, error
    #: Every change of constraint_status() seen during the run (checked every 2 s of robot time):
    #: t [s], the combined-state index `step` and both flags; tells which primitive inserted what.
    constraint_events: list = field(default_factory=list)
    #: Where the wall time went [s] (`dlomimic bench execution` reads it): loop (the C++ 1 kHz
    #: loop) split into control (Cartesian control, IK), physics (Simulator.step), sense and
    #: runner (primitives, recording block); vision (render, detect per grasp); recording (HDF5);
    #: python (the rest); mean contacts, constraint rows and solver iterations per step.
    timing: dict = field(default_factory=dict)
    #: Each insertion on its own (`dlomimic.insertions`, from constraint_events, so to 2 s): robot
    #: time constraint 1 / 2 first held the tube [s] (None: never), the combined-state index then,
    #: and whether it let the tube go again afterwards.
    constraint_1_time_s: float | None = None
    constraint_1_step: int | None = None
    constraint_1_lost: bool = False
    constraint_2_time_s: float | None = None
    constraint_2_step: int | None = None
    constraint_2_lost: bool = False

    @property
    def success(self) -> bool:
        """The final configuration: the tube lies in both constraints at the end."""
        return self.constraint_1 and self.constraint_2

    def to_dict(self) -> dict:
        return asdict(self)


# ---- plan conversion ----------------------------------------------------------------------------
def _step_at(steps, start: float, end: float):
    for s in steps:
        if s.start <= start + 1e-9 and end <= s.end + 1e-9:
            return s
    raise ParameterError(f"no primitive of the plan covers the segment [{start}, {end}] s")


def to_task_plan(plan, demo: Demonstration | None = None) -> "_csim.TaskPlan":
    """The C++ TaskPlan of a `dlomimic.plan.Plan`: one TaskStep per combined state; per arm G
    (reference grasp pose, arc length; with `demo`, the carry to the pose at the end of the grasp
    state), S, M (the chunk of the segment's own samples), I (rest)."""
    task = _csim.TaskPlan()
    for seg in plan.segments:
        specs = {}
        for arm in ("left", "right"):
            letter = getattr(seg, arm)
            step = _step_at(getattr(plan, arm), seg.start, seg.end)
            if letter == "M":
                ref = step.reference
                k0 = int(round((seg.start - step.start) * plan.rate_hz))
                k1 = int(round((seg.end - step.start) * plan.rate_hz)) + 1
                k0, k1 = max(0, k0), min(len(ref), max(k1, k0 + 2))
                chunk = ref if (k0 == 0 and k1 == len(ref)) else ref.slice(k0, k1)
                specs[arm] = _csim.PrimitiveSpec("M", chunk=task.add_chunk(chunk))
            elif letter == "G":
                # The pose at the end of the grasp state (a hand-over: carried while the other arm
                # still supports), repeated relative to the vision-based grasp.
                end_pose = (None if demo is None
                            else demo.arm(arm).pose[min(step.end_index, demo.n_samples - 1)].copy())
                specs[arm] = _csim.PrimitiveSpec("G", setpoint=np.asarray(step.grasp_pose, float),
                                                 arc_length=float(step.grasp_point), carry_to=end_pose)
            elif letter == "S" and demo is not None:
                # The demonstrated support motion (presenting the tube), repeated relative to the
                # current pose before the other arm looks and grasps.
                k0 = min(int(np.searchsorted(demo.t, seg.start)), demo.n_samples - 1)
                k1 = min(int(np.searchsorted(demo.t, seg.end)), demo.n_samples - 1)
                poses = demo.arm(arm).pose
                specs[arm] = _csim.PrimitiveSpec("S", setpoint=poses[k0].copy(), carry_to=poses[k1].copy())
            else:
                specs[arm] = _csim.PrimitiveSpec(letter, setpoint=np.asarray(step.setpoint, float))
        task.add_step(float(seg.start), float(seg.end), specs["left"], specs["right"])
    task.validate()
    return task


# ---- vision-guided grasp ------------------------------------------------------------------------
def _quat_of(rotation: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def _pose_of(transform: np.ndarray) -> np.ndarray:
    return np.concatenate([transform[:3, 3], _quat_of(transform[:3, :3])])


def locate_grasp(simulator, renderer, arc_length: float, reference_pose, *, depth_noise: float = 0.0,
                 seed: int = 0, grasp_offset: float = None, timing: dict | None = None) -> tuple[np.ndarray, Any]:
    """Look-and-move: the grasp pose (7,) in the base frame for the marker at `arc_length`.

    Renders the head camera, adds Gaussian depth noise (std `depth_noise` [m], seeded), detects the
    marker whose arc length is closest to `arc_length` (markers may share colours: of several
    candidates the one nearest the demonstrated grasp position is taken), and returns (pose, detection): position =
    the marker's axis point, rotation = grasp_orientation(R_ref, n) with R_ref the rotation of
    `reference_pose` (7,) (the demonstrated grasp) and n the detected axis, the end-effector
    point (the pad centre) held `grasp_offset` [m] behind the axis along -a (default
    GRASP_OFFSET: the pads reach 0.03 m beyond it; at 0.02 m their tips stay 1 cm below the tube
    axis and clear of the table under a tube lying on it). Raises
    dlomimic.vision.MarkerNotFound when the marker is not visible (a grasp never proceeds on a
    guess). `timing`, if given, receives render_s and detect_s [s]."""
    start = time.perf_counter()
    params = simulator.params
    markers = list(params.markers)
    if not markers:
        raise ParameterError("the scene has no tube markers to grasp")
    k = int(np.argmin([abs(m.arc_length - arc_length) for m in markers]))
    frame = renderer.render(simulator, "head")
    if depth_noise > 0:
        frame.add_depth_noise(depth_noise, int(seed))
    # The head camera is on the robot: its pose in the base frame is known exactly.
    base_T_camera = np.linalg.inv(pose_matrix(simulator.base_pose())) @ pose_matrix(frame.camera_pose)
    rendered = time.perf_counter()
    detection = detect_marker(frame, markers[k].color_a, markers[k].color_b, params.tube_radius + 0.002,
                              name=f"marker{k}", camera_pose=_pose_of(base_T_camera),
                              near=np.asarray(reference_pose, float)[:3])
    if timing is not None:
        timing["render_s"], timing["detect_s"] = rendered - start, time.perf_counter() - rendered
    R_ref = pose_matrix(reference_pose)[:3, :3]
    R = np.asarray(grasp_orientation(R_ref, detection.axis))
    offset = GRASP_OFFSET if grasp_offset is None else grasp_offset
    return np.concatenate([detection.position - offset * R[:, 2], _quat_of(R)]), detection


def locate_grasp_oracle(simulator, arc_length: float, reference_pose, *, grasp_offset: float | None = None):
    """Perfect perception (an oracle for ablations and for scenes whose camera cannot see the
    marker): the same grasp pose as `locate_grasp` but from the simulator's true tube centerline
    at `arc_length` (position and axis n), in the base frame. Returns (pose, axis)."""
    c = simulator.tube_centerline()
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
    world = lambda a: np.array([np.interp(a, s, c[:, i]) for i in range(3)])
    T = np.linalg.inv(pose_matrix(simulator.base_pose()))
    p = T[:3, :3] @ world(arc_length) + T[:3, 3]
    n = T[:3, :3] @ (world(arc_length + 0.01) - world(arc_length - 0.01))
    n /= np.linalg.norm(n)
    R = np.asarray(grasp_orientation(pose_matrix(reference_pose)[:3, :3], n))
    offset = GRASP_OFFSET if grasp_offset is None else grasp_offset
    return np.concatenate([p - offset * R[:, 2], _quat_of(R)]), n


# ---- execution ----------------------------------------------------------------------------------
def _scene_of(demo: Demonstration | None, scene):
    if scene is not None:
        return scene if isinstance(scene, _sim.SceneParams) else _sim.SceneParams.from_dict(dict(scene))
    if demo is not None and demo.scene:
        return _sim.SceneParams.from_dict(demo.scene)
    return _sim.SceneParams()


def _write_extras(path: str, steps: np.ndarray, ex, task, result: ExecutionResult) -> None:
    import h5py

    with h5py.File(path, "r+") as f:
        g = f.require_group("execution")
        g.create_dataset("step", data=steps)
        g.attrs["result"] = json.dumps(result.to_dict())
        g.attrs["states"] = json.dumps([f"{s.left.kind}_l {s.right.kind}_r" for s in task.steps])
        f["sim"].attrs["constraint_1"] = bool(result.constraint_1)
        f["sim"].attrs["constraint_2"] = bool(result.constraint_2)
        # The haptic primitives' logs (Fig. 7): /primitives/<i:04d>, time on the recorded clock.
        chunk_arm = {}
        starts = ex.step_start_times
        chunk_start = {}
        for i, s in enumerate(task.steps):
            for arm in ("left", "right"):
                spec = getattr(s, arm)
                if spec.kind == "M":
                    chunk_arm[spec.chunk] = arm
                    chunk_start[spec.chunk] = starts[i]
        for i in range(task.n_chunks):
            if i not in chunk_start or not math.isfinite(chunk_start[i]):
                continue
            log = ex.haptic_log(i)
            p = f.require_group("primitives").create_group(f"{i:04d}")
            p.attrs["arm"] = chunk_arm[i]
            for key, value in log.items():
                p.create_dataset(key, data=value + (chunk_start[i] if key == "time" else 0.0))


def _timing(wall: float, loop_s: float, recording_s: float, vision: list[dict], robot: dict, simulator) -> dict:
    """ExecutionResult.timing: the wall time split into parts [s] plus per-step solver figures."""
    stats = simulator.step_stats
    steps = max(1, stats["steps"])
    vision_s = sum(v["total_s"] for v in vision)
    timing = {
        "wall_s": wall, "loop_s": loop_s, "control_s": robot["control_s"], "physics_s": robot["physics_s"],
        "sense_s": robot["sense_s"],
        "runner_s": loop_s - robot["control_s"] - robot["physics_s"] - robot["sense_s"],
        "vision_s": vision_s, "vision_per_grasp": vision, "recording_s": recording_s,
        "python_s": wall - loop_s - vision_s - recording_s, "cycles": robot["cycles"],
        "contacts_mean": stats["contacts"] / steps, "constraint_rows_mean": stats["constraint_rows"] / steps,
        "solver_iterations_mean": stats["solver_iterations"] / steps,
    }
    stages = {name: seconds for name, (seconds, calls) in simulator.stage_timers().items() if calls}
    if stages:
        timing["mujoco_stages_s"] = stages
    return timing


def execute(demo_or_plan, condition: str = "normal", seed: int = 0, *, params: AdmittanceParams | None = None,
            time_warp: TimeWarp | None = None, perturb: bool = True, base_error: float | None = None,
            error_direction: str = "box", carry: str = "relative", depth_noise: float = DEPTH_NOISE, scene=None, record: str | os.PathLike | None = None,
            timeout: float | None = None, progress: bool = False, replay: bool = False,
            runner_params=None, perception: str = "vision") -> ExecutionResult:
    """Executes a plan autonomously in the simulator.

    demo_or_plan: a Demonstration, a path to one, a `dlomimic.plan.Plan` or a hand-built
        `dlomimic.sim.TaskPlan` (for the last two pass `scene`, default SceneParams()).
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
        /primitives/<i:04d> haptic logs, sim attrs constraint_1/2).
    timeout: robot-time limit [s] (default: 2.5 x the demonstration + 60 s).
    replay: the baseline of a pure position replay: each Manipulate commands its demonstrated
        poses at the demonstrated speed, ignoring the wrench (TaskRunnerParams.replay).
    perception: "vision" (the paper's look-and-move with the head camera, default) or "oracle"
        (the simulator's true marker pose: perfect perception, `locate_grasp_oracle`).
    """
    from .plan import Plan, extract_plan

    if condition not in CONDITIONS:
        raise ParameterError(f"condition must be one of {', '.join(CONDITIONS)}; got {condition!r}")
    if perception not in ("vision", "oracle"):
        raise ParameterError(f"perception must be 'vision' or 'oracle'; got {perception!r}")
    if carry not in CARRY_MODES:
        raise ParameterError(f"carry must be one of {', '.join(CARRY_MODES)}; got {carry!r}")
    demo = None
    if isinstance(demo_or_plan, (str, os.PathLike)):
        demo = Demonstration.load(demo_or_plan)
        plan = extract_plan(demo)
    elif isinstance(demo_or_plan, Demonstration):
        demo = demo_or_plan
        plan = extract_plan(demo)
    elif isinstance(demo_or_plan, Plan):
        plan = demo_or_plan
    elif isinstance(demo_or_plan, _csim.TaskPlan):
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
    rp = runner_params if runner_params is not None else _csim.TaskRunnerParams()
    rp.admittance = params if params is not None else AdmittanceParams.paper(condition)
    if time_warp is not None:
        rp.delta_tau, rp.delta_tau_min, rp.p_tau = time_warp.delta_tau, time_warp.delta_tau_min, time_warp.p_tau
    demo_duration = task.steps[-1].end - task.steps[0].start
    rp.timeout = timeout if timeout is not None else 2.5 * demo_duration + 60.0
    rp.block_capacity = 2000
    rp.replay = bool(replay)
    rp.absolute_carry = carry == "absolute"
    ex = _csim.SimExecution(simulator, task, rp, testbed_noise=perturbation.tracking_error,
                            seed=perturbation.seed)
    renderer = _sim.Renderer(simulator, scene_params.camera_width, scene_params.camera_height)

    writer = (DemonstrationWriter(record, json.dumps(scene_params.to_dict(), sort_keys=True))
              if record is not None else None)
    steps: list[np.ndarray] = []
    grasps: list[dict] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(demo_duration, 1), unit="s", desc=f"execute {condition}", leave=False,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s(demo) [{elapsed}]")
    wall0 = time.perf_counter()
    reason, message = "", None
    constraint_events, last_status = [], (False, False)
    loop_s = recording_s = 0.0
    vision: list[dict] = []
    try:
        while True:
            tick = time.perf_counter()
            reason = ex.run(2000)
            loop_s += time.perf_counter() - tick
            status_now = tuple(bool(c) for c in simulator.constraint_status())
            if status_now != last_status:
                constraint_events.append({"t": float(simulator.time), "step": int(ex.current_step),
                                          "constraint_1": status_now[0], "constraint_2": status_now[1]})
                last_status = status_now
            if ex.block_size:
                tick = time.perf_counter()
                block = ex.block()
                steps.append(block.pop("step").astype(np.int32))
                if writer is not None:
                    writer.append_block(block)
                ex.clear_block()
                recording_s += time.perf_counter() - tick
            if bar is not None:
                i = ex.current_step
                bar.n = round(min(task.steps[i].start - task.steps[0].start, demo_duration), 1)
                bar.refresh()
            if reason == "need_grasp_target":
                arm, spec = ex.pending_grasp_arm, ex.pending_grasp
                looked = {}
                tick = time.perf_counter()
                try:
                    if perception == "oracle":
                        pose, axis = locate_grasp_oracle(simulator, spec.arc_length, spec.setpoint)
                    else:
                        pose, det = locate_grasp(simulator, renderer, spec.arc_length, spec.setpoint,
                                                 depth_noise=perturbation.depth_noise,
                                                 seed=perturbation.seed * 1000 + len(grasps), timing=looked)
                        axis = det.axis
                except MarkerNotFound as error:
                    reason, message = "marker_not_found", f"{arm} grasp at arc length {spec.arc_length:.3f} m: {error}"
                    break
                finally:
                    vision.append({"total_s": time.perf_counter() - tick, **looked})
                grasps.append({"arm": arm, "arc_length": spec.arc_length, "time": simulator.time,
                               "position": pose[:3].tolist(), "axis": np.asarray(axis).tolist(),
                               "perception": perception})
                ex.set_grasp_target(arm, pose)
                continue
            if reason in ("block_full", "cycles_done"):
                continue
            break
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - wall0
    status = list(simulator.constraint_status())
    timing = _timing(wall, loop_s, recording_s, vision, ex.robot_profile(), simulator)
    reached = int(sum(1 for t in ex.step_start_times if math.isfinite(t)))
    result = ExecutionResult(
        condition=condition, seed=int(seed), constraint_1=bool(status[0]), constraint_2=bool(status[1]),
        time_s=float(ex.elapsed), perturbation=asdict(perturbation), peak_force=float(max(ex.peak_force)),
        reason=reason, message=message if message is not None else ex.message, states_reached=reached, states_total=len(task.steps),
        wall_time_s=wall, path=os.fspath(record) if record is not None else None, grasps=grasps,
        constraint_events=constraint_events, timing=timing, **insertion_fields(constraint_events))
    if writer is not None:
        writer.close()
        _write_extras(os.fspath(record), np.concatenate(steps) if steps else np.zeros(0, np.int32), ex, task,
                      result)
    return result


# ---- `dlomimic execute` -------------------------------------------------------------------------
def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("execute", help="execute a demonstration's plan autonomously in the simulator")
    parser.add_argument("demo", help="demonstration file (.h5)")
    parser.add_argument("--condition", choices=CONDITIONS, default="normal", help="Table I parameter set")
    parser.add_argument("--seed", type=int, default=0, help="perturbation seed (default 0)")
    parser.add_argument("--no-perturbation", action="store_true", help="demonstration's base pose, no noise")
    parser.add_argument("--base-error", type=float, default=None, metavar="M",
                        help=f"bound of the base position error [m] (default {BASE_POSITION_ERROR})")
    parser.add_argument("--error-direction", choices=ERROR_DIRECTIONS, default="box",
                        help="shape of the base error: box (the paper's, default), radial (exact magnitude), "
                             "x (across the constraint walls) or y (along the tube)")
    parser.add_argument("--carry", choices=CARRY_MODES, default="relative",
                        help="grasp carry / support motion: the demonstrated displacement from where the arm "
                             "is (relative, default) or to the demonstrated end position (absolute)")
    parser.add_argument("--record", metavar="OUT.h5", help="record the execution (demonstration schema)")
    parser.add_argument("--perception", choices=("vision", "oracle"), default="vision",
                        help="grasp localisation: head camera (default) or the simulator's truth")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(func=_run)


def _run(args) -> int:
    import sys

    from ._core import Error

    try:
        result = execute(args.demo, args.condition, args.seed, perturb=not args.no_perturbation,
                         base_error=args.base_error, error_direction=args.error_direction, carry=args.carry,
                         record=args.record, progress=not args.json, perception=args.perception)
    except Error as error:
        print(f"dlomimic execute: {error}", file=sys.stderr)
        return 2
    if args.json:
        out = {k: v for k, v in result.to_dict().items() if k != "grasps"}
        print(json.dumps(out, indent=2))
    else:
        p = result.perturbation
        print(f"condition {result.condition}, seed {result.seed}: perturbation dx = {p['dx'] * 1000:+.2f} mm, "
              f"dy = {p['dy'] * 1000:+.2f} mm, dyaw = {p['dyaw'] * 1000:+.3f} mrad")
        for i in (1, 2):
            first = getattr(result, f"constraint_{i}_time_s")
            how = ("never held the tube" if first is None else
                   f"first held at t = {first:.1f} s (state {getattr(result, f'constraint_{i}_step')})"
                   + (", lost again" if getattr(result, f"constraint_{i}_lost") else ", kept"))
            print(f"constraint_{i}: {getattr(result, f'constraint_{i}')}  ({how})")
        print(f"time_s: {result.time_s:.1f}  (wall {result.wall_time_s:.1f} s, stop: {result.reason}: "
              f"{result.message})")
    return 0
