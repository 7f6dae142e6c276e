"""Every benchmark of the project, in one place: functions that measure and return figures (dicts),
printed by `dlomimic bench <name>` and `dlomimic experiment benchmark` (dlomimic.cli); speed is
never asserted in tests.

- `core_figures`: ns per HapticPrimitive step (C++ loop, Python call, NumPy);
- `recording_figures`: segmentation time and the HDF5 recording's size and throughput;
- `render_figures`: offscreen RGB-D frames and marker detection;
- `sim_figures`: the 1 kHz control cycle against the bare physics step;
- `execution_figures`: one full profiled execution (optionally against another git revision);
- `teleop_figures`: the teleoperation loop;
- `robot_figures`: the Python cost per cycle of a Python RobotInterface;
- `measure_throughput`: trials per hour of the experiment executors with 1, 2, ... workers.

`BENCHMARKS` maps the names `dlomimic bench` accepts to these functions.
"""
from __future__ import annotations

import json
import logging
import os
import platform
import sys
import time
from pathlib import Path
from typing import Sequence

log = logging.getLogger(__name__)

def core_figures(n_cpp: int = 200_000, n_python: int = 20_000, n_numpy: int = 2_000) -> dict:
    """ns per HapticPrimitive.step: a C++ loop (GIL released), one Python call per step, and the
    same maths in NumPy (dlomimic.bench_numpy); the primitive tracks a helix with a rotating
    end-effector under a constant 5 N / 0.2 Nm external wrench (so the gains do adapt)."""

    import numpy as np

    from ._core import AdmittanceParams, HapticPrimitive, TimeWarp, Trajectory, time_haptic_primitive_steps
    from .bench_numpy import NumpyHapticPrimitive

    dt = 0.001
    T = int(1.2 * max(n_cpp, n_python, n_numpy)) + 2  # never finishes during the measurement
    t = np.arange(T) * dt
    half = 0.05 * t
    poses = np.column_stack([0.5 + 0.05 * np.cos(t), 0.05 * np.sin(t), 0.3 + 0.01 * t,
                             np.cos(half), np.zeros(T), np.zeros(T), np.sin(half)])
    wrenches = np.column_stack([np.zeros((T, 2)), np.full(T, -2.0), np.zeros((T, 3))])
    trajectory = Trajectory(poses, wrenches, dt)
    params = AdmittanceParams.paper("normal")
    wrench = np.array([0.0, 3.0, 4.0, 0.2, 0.0, 0.0])

    def primitive():
        return HapticPrimitive(trajectory, params, TimeWarp(), log_capacity=1)

    cpp_ns = time_haptic_primitive_steps(primitive(), wrench, dt, n_cpp) / n_cpp

    python_primitive = primitive()
    step = python_primitive.step
    start = time.perf_counter_ns()
    for _ in range(n_python):
        step(wrench, dt)
    python_ns = (time.perf_counter_ns() - start) / n_python

    numpy_primitive = NumpyHapticPrimitive(poses, wrenches, params)
    start = time.perf_counter_ns()
    for _ in range(n_numpy):
        numpy_primitive.step(wrench, dt)
    numpy_ns = (time.perf_counter_ns() - start) / n_numpy

    return {
        "cpp_loop_ns_per_step": float(cpp_ns),
        "python_call_ns_per_step": float(python_ns),
        "numpy_ns_per_step": float(numpy_ns),
        "python_call_over_cpp_loop": float(python_ns / cpp_ns),
        "numpy_over_cpp_loop": float(numpy_ns / cpp_ns),
        "numpy_over_python_call": float(numpy_ns / python_ns),
        "target_cpp_under_1us": bool(cpp_ns < 1000.0),
        "target_numpy_over_cpp_at_least_200x": bool(numpy_ns / cpp_ns >= 200.0),
        "steps": {"cpp": n_cpp, "python": n_python, "numpy": n_numpy},
    }


def recording_figures(seconds: float = 60.0, repeats: int = 10) -> dict:
    """Segmentation time of a 120 s, 1 kHz demonstration with the paper's grasp sequence (target
    < 5 ms), and the demonstration file: size per minute at 1 kHz (no camera), write throughput of
    `append_block` and cost of one-sample `append`."""
    import tempfile

    import numpy as np

    from ._core import segment
    from .recording.schema import STREAMS
    from .recording.writer import DemonstrationWriter

    dt = 1e-3
    t = np.arange(120001) * dt
    y = [np.zeros(t.size), np.zeros(t.size)]
    velocity = [np.zeros(t.size), np.zeros(t.size)]
    for arm, close, release in [(0, 10, 30), (1, 20, 45), (1, 55, 72), (0, 65, 88), (1, 80, 105)]:
        y[arm][(t >= close) & (t < release)] = 0.3 + 0.4 * arm
        velocity[arm][(t >= close - 4) & (t < close - 1)] = 0.1  # approach, then 1 s still
    pos = [np.column_stack([np.cumsum(v) * dt, np.zeros(t.size), np.zeros(t.size)]) for v in velocity]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        segment(t, y[0], y[1], pos[0], pos[1])
        times.append(time.perf_counter() - start)

    n = int(seconds * 1000)
    rng = np.random.default_rng(0)
    block = {"t": np.arange(n) * dt}
    for path, cols in STREAMS:
        if path != "t":
            block[path] = rng.standard_normal((n,) if cols is None else (n, cols))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "bench.h5")
        start = time.perf_counter()
        with DemonstrationWriter(path, {}) as writer:
            writer.append_block(block)
        block_s = time.perf_counter() - start
        size = os.path.getsize(path)
        samples = [{p: a[i] for p, a in block.items()} for i in range(3000)]
        start = time.perf_counter()
        with DemonstrationWriter(os.path.join(tmp, "samples.h5"), {}) as writer:
            for sample in samples:
                writer.append(sample)
        sample_s = time.perf_counter() - start
    return {
        "segment_120s_1kHz_ms_min": 1e3 * min(times),
        "segment_120s_1kHz_ms_median": 1e3 * float(np.median(times)),
        "segment_target_under_5ms": bool(min(times) < 5e-3),
        "file_MB_per_minute_1kHz": size / 1e6 * 60.0 / seconds,
        "append_block_MB_per_s": size / 1e6 / block_s,
        "append_block_realtime_factor": seconds / block_s,
        "append_one_sample_us": 1e6 * sample_s / len(samples),
    }


def render_figures(frames: int = 20) -> dict:
    """Offscreen RGB-D rendering of the default scene's head camera (OSMesa, software) and marker
    detection on it: milliseconds per frame, the first frame (GL context creation) apart."""

    import numpy as np

    from .perception import detection
    from .simulation.simulator import Simulator

    simulator = Simulator()
    params = simulator.params
    start = time.perf_counter()
    simulator.render_rgbd("head")
    first_s = time.perf_counter() - start
    times = []
    for i in range(frames):
        start = time.perf_counter()
        frame = simulator.render_rgbd("head", depth_noise=0.002, seed=i)
        times.append(time.perf_counter() - start)
    detect = []
    for i, marker in enumerate(params.markers):
        start = time.perf_counter()
        try:
            detection.detect_marker(frame, marker.color_a, marker.color_b, params.tube_radius + 0.002,
                                    tube_radius=params.tube_radius)
        except detection.MarkerNotFound:
            pass
        detect.append(time.perf_counter() - start)
    return {
        "image": f"{frame.width}x{frame.height}",
        "rgbd_frame_ms_median": 1e3 * float(np.median(times)),
        "rgbd_frame_ms_min": 1e3 * min(times),
        "first_frame_with_context_ms": 1e3 * first_s,
        "detect_marker_ms_median": 1e3 * float(np.median(detect)),
    }


def sim_figures(steps: int = 3000, frames: int = 5) -> dict:
    """The simulated robot against the bare physics of the default scene, both in C++ loops
    (dlomimic.simulation.time_sim_robot): bare mj_step, the full 1 kHz control cycle (IK for both arms,
    servo targets, the physics step with gravity compensation, kinematics refresh, sensing, safety
    check), the overhead ratio (target <= 10 %) and the real-time factor; plus the render time per
    RGB-D frame of the head camera if the renderer is built."""

    import numpy as np

    from .simulation import simulator as sim

    simulator = sim.Simulator()
    timing = sim._sim.time_sim_robot(simulator, steps)
    period_us = 1e6 * simulator.timestep
    figures = {
        "bare_mj_step_us": timing["bare_step_us"],
        "control_cycle_us": timing["control_cycle_us"],
        "control_overhead": timing["control_cycle_us"] / timing["bare_step_us"] - 1.0,
        "target_overhead_at_most_10pct": bool(timing["control_cycle_us"] <= 1.1 * timing["bare_step_us"]),
        "ik_us_per_arm": timing["ik_us"],
        "refresh_and_sense_us": timing["refresh_sense_us"],
        "real_time_factor": period_us / timing["control_cycle_us"],
        "contacts": timing["contacts"],
        "steps": timing["steps"],
    }
    if hasattr(sim.Simulator, "render_rgbd"):
        simulator.render_rgbd("head")  # GL context creation apart
        times = []
        for _ in range(frames):
            start = time.perf_counter()
            simulator.render_rgbd("head")
            times.append(time.perf_counter() - start)
        figures["rgbd_frame_ms_median"] = 1e3 * float(np.median(times))
    else:
        figures["rgbd_frame_ms_median"] = "skipped: no renderer in dlomimic.simulation"
    return figures


# ---- `dlomimic bench execution`: one FULL autonomous execution, profiled ------------------------


#: The README's Results use this demonstration; `bench execution` records it there when missing.
DEFAULT_DEMO = "results/demo.h5"

# The measurement a revision under comparison runs in a subprocess: public API only (every build
# since the first execution has it), so the same script times the current and an older build.
_TIMED_EXECUTION = """
import json, sys, time
import dlomimic
from dlomimic import sim
demo, condition, seed, perception = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
record = sys.argv[5] if len(sys.argv) > 5 and sys.argv[5] else None  # a path: the execution is recorded
demo = dlomimic.Demonstration.load(demo)
# The scene as recorded, less the fields this build does not know (added since): their defaults.
known = sim.SceneParams().to_dict()
scene = sim.SceneParams.from_dict({k: v for k, v in demo.scene.items() if k in known})
cpu0, wall0 = time.process_time(), time.perf_counter()
if hasattr(dlomimic, "RunOptions"):  # a revision with the typed options
    run = dlomimic.RunOptions(perception=perception, record=record, overwrite=True)
    result = dlomimic.execute(demo, condition, seed, run=run, scene=scene)
else:
    result = dlomimic.execute(demo, condition, seed, perception=perception, scene=scene)
print(json.dumps({"robot_time_s": result.time_s, "wall_time_s": time.perf_counter() - wall0,
                  "cpu_s": time.process_time() - cpu0,
                  "reason": getattr(result.reason, "name", result.reason),  # a RunReason, or text in older builds
                  "constraint_1": result.constraint_1, "constraint_2": result.constraint_2,
                  "peak_force": result.peak_force,
                  # older builds have no timing breakdown
                  "recording_s": getattr(result, "timing", {}).get("recording_s")}))
"""


def ensure_demo(path: str | None) -> str:
    """The demonstration to execute: `path`, or DEFAULT_DEMO, recorded (seed 0) if it is missing."""
    import sys

    demo = path or DEFAULT_DEMO
    if not os.path.exists(demo):
        if path is not None:
            raise FileNotFoundError(f"no demonstration at {path!r}")
        from .simulation.operator import record_demonstration

        os.makedirs(os.path.dirname(demo) or ".", exist_ok=True)
        log.info("recording the seed-0 virtual-operator demonstration to %s ...", demo)
        record_demonstration(demo, seed=0)
    return demo


def execution_profile(demo: str, condition: str = "normal", seed: int = 0, perception: str = "vision",
                      record: bool = False) -> dict:
    """One full execution of `demo` (the seed-0 virtual-operator demonstration by default), with
    MuJoCo's stage timers on: robot time, wall time, real-time factor, CPU seconds and the share of
    the wall time of each part (ExecutionResult.timing). record: the execution is recorded (to a
    temporary file, its size reported), as `execute --record` does."""
    import tempfile

    from .simulation import simulator as sim
    from .execution.simulated import execute
    from .execution.options import RunOptions

    sim.enable_stage_timers(True)
    folder = tempfile.TemporaryDirectory()
    path = os.path.join(folder.name, "execution.h5") if record else None
    try:
        cpu0 = time.process_time()
        result = execute(demo, condition, seed, run=RunOptions(perception=perception, record=path))
        cpu = time.process_time() - cpu0
        recorded = None
        if record:
            import h5py

            with h5py.File(path) as f:
                recorded = {"file_mb": os.path.getsize(path) / 1e6, "samples": int(f["t"].shape[0]),
                            "sim_state_samples": int(f["sim_state/t"].shape[0]) if "sim_state" in f else 0,
                            "sim_state_mb": (sum(f[f"sim_state/{k}"].id.get_storage_size() for k in f["sim_state"])
                                             / 1e6 if "sim_state" in f else 0.0)}
    finally:
        sim.enable_stage_timers(False)
        folder.cleanup()
    t = result.timing
    wall = t["wall_s"]
    parts = {"physics": t["physics_s"], "control_ik": t["control_s"], "sensing": t["sense_s"],
             "task_runner": t["runner_s"], "vision": t["vision_s"], "recording": t["recording_s"],
             "python": t["python_s"]}
    stages = t.get("mujoco_stages_s", {})
    accounted = sum(v for k, v in stages.items() if "/" not in k)
    physics_stages = {k: v for k, v in stages.items()}
    physics_stages["integration_and_checks"] = t["physics_s"] - accounted
    vision = t["vision_per_grasp"]
    return {
        "demonstration": demo,
        "condition": condition,
        "seed": seed,
        "perception": perception,
        "outcome": {"reason": result.reason.name, "constraint_1": result.constraint_1,
                    "constraint_2": result.constraint_2, "peak_force": result.peak_force},
        **({"recorded": recorded} if record else {}),
        "robot_time_s": result.time_s,
        "wall_time_s": wall,
        "real_time_factor": result.time_s / wall,
        "cpu_s": cpu,
        "us_per_cycle": 1e6 * wall / max(1, t["cycles"]),
        "parts_s": parts,
        "parts_share": {k: v / wall for k, v in parts.items()},
        "physics_stages_s": physics_stages,
        "physics_stages_share_of_physics": {k: v / t["physics_s"] for k, v in physics_stages.items()},
        "vision": {"grasps": len(vision), "total_s": t["vision_s"],
                   "capture_s_per_grasp": [v.get("capture_s") for v in vision],
                   "detect_s_per_grasp": [v.get("detect_s") for v in vision]},
        "contacts_mean": t["contacts_mean"],
        "constraint_rows_mean": t["constraint_rows_mean"],
        "solver_iterations_mean": t["solver_iterations_mean"],
    }


def build_revision(rev: str) -> Path:
    """The python/ folder of `rev`'s checkout with its _core module built (cached under
    build/compare/<commit>): a detached git worktree, CMake in Release, the module target only."""
    import subprocess
    import sys

    top = Path(subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                              check=True).stdout.strip())
    sha = subprocess.run(["git", "-C", str(top), "rev-parse", "--verify", f"{rev}^{{commit}}"],
                         capture_output=True, text=True, check=True).stdout.strip()
    root = top / "build" / "compare" / sha[:12]
    module_dir = root / "python" / "dlomimic"
    if not any(module_dir.glob("_core*.so")):
        if not root.exists():
            subprocess.run(["git", "-C", str(top), "worktree", "add", "--detach", str(root), sha], check=True,
                           capture_output=True)
        log.info("building %s (%s) in %s ...", rev, sha[:12], root)
        build = root / "build"
        subprocess.run(["cmake", "-S", str(root), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                        "-DDLOMIMIC_BUILD_TESTS=OFF", "-DDLOMIMIC_BUILD_BENCHMARKS=OFF",
                        f"-DDLOMIMIC_MODULE_DIR={module_dir}", f"-DPython_EXECUTABLE={sys.executable}"],
                       check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build), "-j", str(os.cpu_count() or 1), "--target", "_core"],
                       check=True, capture_output=True)
    return root / "python"


def timed_execution(python_dir, demo: str, condition: str, seed: int, perception: str,
                    record: bool = False) -> dict:
    """Times one execution in a fresh interpreter that imports dlomimic from `python_dir` (recorded
    to a temporary file if `record`)."""
    import subprocess
    import sys
    import tempfile

    env = dict(os.environ, PYTHONPATH=str(python_dir))
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "execution.h5") if record else ""
        run = subprocess.run([sys.executable, "-c", _TIMED_EXECUTION, demo, condition, str(seed), perception, path],
                             capture_output=True, text=True, env=env)
    if run.returncode != 0:
        from . import Error
        raise Error(f"the timed execution with dlomimic from {python_dir} failed:\n{run.stderr.strip()}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def compare_figures(rev: str, demo: str, condition: str, seed: int, perception: str, repeats: int,
                    record: bool = False) -> dict:
    """This checkout against `rev`, interleaved (this, rev, this, rev, ...) in one run so the load
    of the machine hits both alike: best and median wall time, real-time factor, and the ratios."""
    import statistics

    other = build_revision(rev)
    here = Path(__file__).resolve().parents[1]
    runs = {"this": [], rev: []}
    for _ in range(repeats):
        runs["this"].append(timed_execution(here, demo, condition, seed, perception, record))
        runs[rev].append(timed_execution(other, demo, condition, seed, perception, record))

    def summary(rs):
        walls = [r["wall_time_s"] for r in rs]
        return {"robot_time_s": rs[0]["robot_time_s"], "wall_time_s_best": min(walls),
                "wall_time_s_median": statistics.median(walls), "cpu_s_best": min(r["cpu_s"] for r in rs),
                "real_time_factor_best": rs[0]["robot_time_s"] / min(walls),
                **({"recording_s_best": min(r["recording_s"] for r in rs)}
                   if record and all(r.get("recording_s") is not None for r in rs) else {}),
                "outcome": {k: rs[0][k] for k in ("reason", "constraint_1", "constraint_2", "peak_force")}}

    this, that = summary(runs["this"]), summary(runs[rev])
    return {"repeats": repeats, "this": this, rev: that,
            "speedup_wall_best": that["wall_time_s_best"] / this["wall_time_s_best"],
            "speedup_cpu_best": that["cpu_s_best"] / this["cpu_s_best"],
            "real_time_factor_ratio": this["real_time_factor_best"] / that["real_time_factor_best"]}


def execution_figures(demo: str | None = None, condition: str = "normal", seed: int = 0,
                      perception: str = "vision", compare: str | None = None, repeats: int = 2,
                      record: bool = False) -> dict:
    """`execution_profile` of `demo` (DEFAULT_DEMO, recorded if missing, for None); with `compare`
    (a git revision) also `compare_figures` against that revision's build; `record`: every
    execution is recorded, as with `execute --record`."""
    demo = ensure_demo(demo)
    figures = execution_profile(demo, condition, seed, perception, record)
    if compare:
        figures["compare"] = compare_figures(compare, demo, condition, seed, perception, repeats, record)
    return figures


def teleop_figures(steps: int = 3000) -> dict:
    """The teleoperation loop (TeleopSession: two hand models, two bilateral couplings, SimRobot,
    recording, C++ 1 kHz) against the bare physics of the same scene (Simulator.step), and the
    bilateral coupling step alone through one Python call."""

    import numpy as np

    from ._core import BilateralCoupling
    from .simulation import simulator as sim

    bare = sim.Simulator()
    start = time.perf_counter()
    bare.step(steps)
    bare_us = 1e6 * (time.perf_counter() - start) / steps
    simulator = sim.Simulator()
    session = sim.TeleopSession(simulator)
    target = np.asarray(session.pose("right"))
    target[:3] += [0.05, 0.0, 0.05]
    session.move_to("right", target, steps / 2000.0)
    start = time.perf_counter()
    done = 0
    while done < steps:
        done += len(session.run(min(1000, steps - done))["t"])
    teleop_us = 1e6 * (time.perf_counter() - start) / steps
    coupling = BilateralCoupling()
    f = np.zeros(6)
    start = time.perf_counter()
    for _ in range(10000):
        coupling.step(f, f, 0.001)
    python_step_us = 1e6 * (time.perf_counter() - start) / 10000
    return {
        "bare_mj_step_us": bare_us,
        "teleop_us_per_cycle": teleop_us,
        "teleop_over_bare_physics": teleop_us / bare_us,
        "teleop_real_time_factor": 1e6 / teleop_us / 1e3,
        "coupling_step_python_call_us": python_step_us,
    }


def robot_figures(cycles: int = 20000, sim_cycles: int = 3000) -> dict:
    """The Python cost per control cycle of a Python `RobotInterface`, two ways:

    - a do-nothing Python robot (returns a prebuilt ArmState, counts steps) under the TaskRunner
      running a Manipulate: the whole cycle is the ~10 calls into Python (GIL, arguments, ArmState
      conversion) plus the runner's own few microseconds;
    - the SimRobot driven directly vs through a pass-through Python wrapper (every call forwarded,
      a fresh ArmState per arm per cycle, like examples/02_drive_a_robot.py): the difference is
      what wrapping a vendor SDK in Python costs on top of the SDK itself."""

    import numpy as np

    from .simulation import simulator as sim
    from ._core import ArmState, IdleSpec, ManipulateSpec, RobotInterface, TaskPlan, TaskRunner, TaskRunnerParams, Trajectory

    pose = {"left": np.r_[0.5, 0.1, 0.3, 1.0, 0.0, 0.0, 0.0], "right": np.r_[0.5, -0.3, 0.3, 1.0, 0.0, 0.0, 0.0]}

    class Idle(RobotInterface):
        def __init__(self):
            super().__init__()
            self.k = 0
            self.states = {arm: ArmState(pose=pose[arm], wrench=np.zeros(6)) for arm in pose}

        def time(self):
            return self.k * 0.001

        def period(self):
            return 0.001

        def state(self, arm):
            return self.states[arm]

        def testbed_pose_estimate(self):
            return pose["left"]

        def command_pose(self, arm, p):
            return None

        def command_gripper(self, arm, force):
            return None

        def step(self):
            self.k += 1

        def fault(self):
            return ""

    class Wrapped(RobotInterface):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def time(self):
            return self.inner.time()

        def period(self):
            return self.inner.period()

        def state(self, arm):
            s = self.inner.state(arm)
            return ArmState(pose=s.pose, wrench=s.wrench, q=s.q, qd=s.qd, gripper_opening=s.gripper_opening,
                            gripper_command=s.gripper_command, grasp_point=s.grasp_point)

        def testbed_pose_estimate(self):
            return self.inner.testbed_pose_estimate()

        def command_pose(self, arm, p):
            self.inner.command_pose(arm, p)

        def command_gripper(self, arm, force):
            self.inner.command_gripper(arm, force)

        def step(self):
            self.inner.step()

        def fault(self):
            return self.inner.fault()

    def hold_plan(left, right, n):
        plan = TaskPlan()
        chunk = plan.add_chunk(Trajectory(np.tile(left, (n, 1)), np.zeros((n, 6)), 0.001))
        plan.add_step(0.0, n * 0.001, ManipulateSpec(chunk=chunk), IdleSpec(rest=right))
        return plan

    def us_per_cycle(robot, plan, n):
        params = TaskRunnerParams()
        params.block_capacity = n + 10
        runner = TaskRunner(robot, plan, params)
        start = time.perf_counter()
        runner.run(n)
        return 1e6 * (time.perf_counter() - start) / runner.cycles

    python_robot_us = us_per_cycle(Idle(), hold_plan(pose["left"], pose["right"], 2 * cycles), cycles)
    simulator = sim.Simulator()
    simulator.reset()
    state0 = simulator.save()
    rest = {arm: simulator.ee_pose(arm) for arm in ("left", "right")}
    direct, wrapped = [], []
    for _ in range(3):  # interleaved: the machine's load hits both alike
        simulator.restore(state0)
        direct.append(us_per_cycle(sim.SimRobot(simulator), hold_plan(rest["left"], rest["right"], 2 * sim_cycles),
                                   sim_cycles))
        simulator.restore(state0)
        wrapped.append(us_per_cycle(Wrapped(sim.SimRobot(simulator)),
                                    hold_plan(rest["left"], rest["right"], 2 * sim_cycles), sim_cycles))
    return {
        "python_robot_us_per_cycle": python_robot_us,
        "sim_robot_direct_us_per_cycle": min(direct),
        "sim_robot_wrapped_us_per_cycle": min(wrapped),
        "python_wrapper_cost_us_per_cycle": min(wrapped) - min(direct),
    }


def measure_throughput(demo: str | Path, out: str | Path, *, trials: int = 2, worker_counts: Sequence[int] = (1, 2),
                       condition: str = "normal", first_seed: int = 0, trial_function=None,
                       options=None) -> dict:
    """Run the same `trials` trials (no cache) once per worker count; the wall time includes starting
    the worker processes. Also reports the mean CPU time per trial and the speed-up it implies on
    idle cores (`cpu_bound_speedup_*`), and the load average (the wall-clock figures are only
    meaningful on an otherwise idle machine). Writes benchmark.json and benchmark.png in `out`.
    trial_function: the experiments' trial function (default: the simulation,
    `dlomimic.experiments.run_execution_trial`); options: the executions' (a TrialOptions; None:
    the paper's)."""
    from .experiments.executors import run_trials
    from .experiments.trials import TrialOptions, paired_specs, run_execution_trial
    from .figures import plot_benchmark

    trial_function = run_execution_trial if trial_function is None else trial_function
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    specs = paired_specs(demo, [condition], trials, first_seed=first_seed,
                         options=TrialOptions() if options is None else options)
    figures: dict = {"trial_function": f"{trial_function.__module__}.{trial_function.__qualname__}",
                     "trials": trials, "condition": condition, "cpus": os.cpu_count(),
                     "machine": f"{platform.node()} {platform.machine()}"}
    rates = {}
    for workers in worker_counts:
        start = time.perf_counter()
        records = run_trials(specs, trial_function, workers=workers)
        wall = time.perf_counter() - start
        rates[workers] = trials / wall * 3600.0
        figures[f"wall_s_{workers}_workers"] = wall
        figures[f"trials_per_hour_{workers}_workers"] = rates[workers]
        figures[f"mean_trial_s_{workers}_workers"] = sum(r["wall_s"] for r in records) / len(records)
        figures[f"mean_trial_cpu_s_{workers}_workers"] = sum(r["cpu_s"] for r in records) / len(records)
    base = min(rates)
    for workers in rates:
        figures[f"speedup_{workers}_workers"] = rates[workers] / rates[base]
        # What the speed-up would be on idle cores: W workers, each as fast as its CPU time allows
        # (on a shared machine the wall clock also counts other users' processes).
        figures[f"cpu_bound_speedup_{workers}_workers"] = (
            workers * figures[f"mean_trial_cpu_s_{base}_workers"] / figures[f"mean_trial_cpu_s_{workers}_workers"])
    try:
        figures["load_average_1min"] = os.getloadavg()[0]
    except OSError:
        pass
    (out / "benchmark.json").write_text(json.dumps(figures, indent=2))
    plot_benchmark(rates, out / "benchmark.png", f"{figures['trial_function']}, {trials} trials")
    return figures


#: `dlomimic bench <name>`: name -> function() -> figures (execution_figures takes its options).
BENCHMARKS = {"core": core_figures, "recording": recording_figures, "render": render_figures,
              "sim": sim_figures, "execution": execution_figures, "teleop": teleop_figures,
              "robot": robot_figures}
