"""Robot sessions (dlomimic.execution.session.run_plan, dlomimic.RobotInterface subclassed in Python): a
Python robot runs a plan to the end; an exception in step(), an overrunning robot and a NaN state
end the session with `robot_fault`, the arms held and a loadable recording; a robot without
contact sensing (grasp point NaN) grasps by the gripper opening.

The robot here is kinematic: the end-effector is where it was commanded, the closed gripper holds
the tube (opening = the tube's diameter) when it closed within 5 mm of TUBE_POSITION, else it closes
fully (opening 0); the grasp point is ARC when holding (or NaN with `sense_grasp_point=False`)."""
import json
import math

import numpy as np
import pytest

import dlomimic
from dlomimic import ArmState, RobotInterface, RunReason, SessionOptions, run_plan
from dlomimic.core import GraspSpec, IdleSpec, ManipulateSpec, TaskPlan, TaskRunnerParams

PERIOD = 0.001
TUBE_POSITION = np.array([0.5, 0.1, 0.05])
ARC = 0.25
DIAMETER = 0.04
#: The kinematic robot's set-up: a tube of DIAMETER, the base at the world origin.
SCENE = {"tube_radius": DIAMETER / 2, "base_x": 0.0, "base_y": 0.0, "base_yaw": 0.0}
OPEN = 0.07
Q = np.array([1.0, 0.0, 0.0, 0.0])
START = {"left": np.r_[0.4, 0.0, 0.3, Q], "right": np.r_[0.4, -0.3, 0.3, Q]}


class KinematicRobot(RobotInterface):
    """Pose follows the command at once; time = cycles x PERIOD (exact)."""

    def __init__(self, sense_grasp_point=True):
        super().__init__()
        self.k = 0
        self.sense_grasp_point = sense_grasp_point
        self.pose = {arm: START[arm].copy() for arm in START}
        self.command = {arm: START[arm].copy() for arm in START}
        self.grip = {"left": 0.0, "right": 0.0}
        self.holding = {"left": False, "right": False}
        self.calls = {"command_pose": 0, "command_gripper": 0, "step": 0}
        self.log = []  # (call, arm, value) after the first fault

    def time(self):
        return self.k * PERIOD

    def period(self):
        return PERIOD

    def opening(self, arm):
        if self.grip[arm] <= 0.0:
            return OPEN
        return DIAMETER if self.holding[arm] else 0.0

    def state(self, arm):
        grasp_point = (ARC if self.holding[arm] else 0.0) if self.sense_grasp_point else math.nan
        return ArmState(pose=self.pose[arm], wrench=np.zeros(6), q=np.zeros(7), qd=np.zeros(7),
                        gripper_opening=self.opening(arm), gripper_command=self.grip[arm],
                        grasp_point=grasp_point)

    def testbed_pose_estimate(self):
        return [0.7, 0.0, 0.72, 1.0, 0.0, 0.0, 0.0]

    def command_pose(self, arm, pose):
        self.calls["command_pose"] += 1
        self.command[arm] = np.array(pose, float)

    def command_gripper(self, arm, force):
        self.calls["command_gripper"] += 1
        self.grip[arm] = force

    def step(self):
        self.calls["step"] += 1
        self.k += 1
        for arm in START:
            self.pose[arm] = self.command[arm].copy()
            near = np.linalg.norm(self.pose[arm][:3] - TUBE_POSITION) < 0.005
            # A closed gripper keeps what it closed on until it opens.
            self.holding[arm] = self.grip[arm] > 0.0 and (self.holding[arm] or near)

    def fault(self):
        return ""


class TruthLocator:
    """Perfect perception of the fake tube: the grasp pose at TUBE_POSITION, reference rotation."""

    name = "truth"
    last_axis = np.array([0.0, 1.0, 0.0])

    def locate(self, arm, spec):
        return np.r_[TUBE_POSITION, spec.grasp_pose[3:]]


def grasp_plan(manipulate_seconds=0.5):
    """Left: Grasp the tube, Manipulate (carry +2 cm along x over `manipulate_seconds` of
    demonstration), Idle back to its start; right: Idle at its start throughout."""
    plan = TaskPlan()
    n = int(manipulate_seconds / PERIOD) + 1
    poses = np.tile(np.r_[TUBE_POSITION, Q], (n, 1))
    poses[:, 0] += np.linspace(0.0, 0.02, n)
    chunk = plan.add_chunk(dlomimic.core.Trajectory(poses, np.zeros((n, 6)), PERIOD))
    rest_l, rest_r = IdleSpec(rest=START["left"]), IdleSpec(rest=START["right"])
    plan.add_step(0.0, 1.0, GraspSpec(grasp_pose=np.r_[TUBE_POSITION, Q], arc_length=ARC), rest_r)
    plan.add_step(1.0, 1.0 + manipulate_seconds, ManipulateSpec(chunk=chunk), rest_r)
    plan.add_step(1.0 + manipulate_seconds, 2.0 + manipulate_seconds, rest_l, rest_r)
    return plan


def params():
    p = TaskRunnerParams()
    p.look_offset = np.zeros(3)
    return p


def test_arm_state_is_built_with_keywords_and_checks_shapes():
    s = ArmState(pose=[1, 2, 3, 1, 0, 0, 0], wrench=np.arange(6.0), gripper_opening=0.04, gripper_command=60.0)
    assert s.pose.tolist() == [1, 2, 3, 1, 0, 0, 0] and s.wrench.tolist() == list(range(6))
    assert s.gripper_opening == 0.04 and s.gripper_command == 60.0
    # Not measured unless given: joints and the grasp point.
    assert np.isnan(s.grasp_point) and np.isnan(s.q).all() and np.isnan(s.qd).all()
    with pytest.raises(dlomimic.ParameterError, match=r"^ArmState: pose must have shape \(7,\), got \(6,\)$"):
        ArmState(pose=np.zeros(6))
    with pytest.raises(TypeError):
        ArmState(np.zeros(7))  # keywords only


def test_a_python_robot_runs_a_plan_to_the_end(tmp_path):
    robot = KinematicRobot()
    path = tmp_path / "session.h5"
    result = run_plan(grasp_plan(), robot, TruthLocator(), params=params(),
                      options=SessionOptions(record=path), scene=SCENE)
    assert result.reason == RunReason.done, result.message
    assert result.states_reached == result.states_total == 3
    assert result.constraint_1 is None and result.pacing is None  # no judge, not realtime
    assert result.grasps[0]["arm"] == "left" and result.grasps[0]["perception"] == "truth"
    # The Grasp closed at the tube: the robot held it, and the Idle released it at the start pose.
    assert not robot.holding["left"] and robot.grip["left"] == 0.0
    np.testing.assert_allclose(robot.pose["left"], START["left"], atol=1e-9)
    np.testing.assert_allclose(robot.pose["right"], START["right"], atol=1e-9)
    demo = dlomimic.Demonstration.load(path)
    # One recorded sample per step() of the robot, on the robot's clock.
    assert demo.n_samples == robot.calls["step"]
    np.testing.assert_allclose(demo.t, PERIOD * np.arange(1, robot.calls["step"] + 1), atol=1e-12)
    assert result.time_s == pytest.approx(demo.t[-1] - 0.0)
    # The Manipulate carried the tube towards the reference's end (+2 cm in x); with no force the
    # admittance lags the moving reference (eq. 1), so the arm moves forward but not beyond it.
    held = demo.arm("left").grasp_point == ARC
    x = demo.arm("left").pose[held, 0]
    assert held.any() and np.all(np.diff(x) >= -1e-12) and TUBE_POSITION[0] + 1e-3 < x[-1] <= TUBE_POSITION[0] + 0.02


class FailingStepRobot(KinematicRobot):
    """step() raises once the robot's clock reaches FAIL_AT_CYCLE x PERIOD."""

    FAIL_AT_CYCLE = 20000

    def step(self):
        if self.k >= self.FAIL_AT_CYCLE:
            self.faulted = True
            raise RuntimeError("driver connection lost")
        super().step()

    def command_pose(self, arm, pose):
        if getattr(self, "faulted", False):
            self.log.append(("command_pose", arm, np.array(pose, float)))
        super().command_pose(arm, pose)

    def command_gripper(self, arm, force):
        if getattr(self, "faulted", False):
            self.log.append(("command_gripper", arm, force))
        super().command_gripper(arm, force)


def test_a_robot_whose_step_raises_at_20_s_is_held_and_the_recording_loads(tmp_path):
    robot = FailingStepRobot()
    path = tmp_path / "fault.h5"
    result = run_plan(grasp_plan(manipulate_seconds=30.0), robot, TruthLocator(), params=params(),
                      options=SessionOptions(record=path), scene=SCENE)
    assert result.reason == RunReason.robot_fault
    assert result.message.startswith(
        "robot fault at t = 20.000 s: RobotInterface.step() raised RuntimeError: driver connection lost")
    assert result.message.endswith("both arms commanded to hold their poses")
    # The hold: each arm commanded once to the pose it had at the fault; grippers unchanged.
    assert [(c, a) for c, a, _ in robot.log] == [("command_pose", "left"), ("command_pose", "right")]
    for _, arm, pose in robot.log:
        np.testing.assert_array_equal(pose, robot.pose[arm])
    assert robot.grip["left"] == TaskRunnerParams().manipulate_grip_force
    demo = dlomimic.Demonstration.load(path)  # closed, complete up to the fault
    assert demo.n_samples == 20000 and demo.t[-1] == pytest.approx(20.0, abs=1e-12)
    assert result.time_s == pytest.approx(20.0 - 0.0)


class NanWrenchRobot(KinematicRobot):
    def state(self, arm):
        s = super().state(arm)
        if arm == "left" and self.k >= 1000:
            s.wrench = np.array([0.0, 0.0, math.nan, 0.0, 0.0, 0.0])
        return s


def test_a_nan_state_stops_the_session_before_it_is_recorded(tmp_path):
    robot = NanWrenchRobot()
    path = tmp_path / "nan.h5"
    result = run_plan(grasp_plan(), robot, TruthLocator(), params=params(),
                      options=SessionOptions(record=path), scene=SCENE)
    assert result.reason == RunReason.robot_fault
    assert result.message.startswith(
        "robot fault: non-finite state: the left arm's wrench is not finite at t = 1.000 s")
    assert "hold their poses" in result.message
    # Held where it was (the pose is finite), commanded exactly once more per arm after the fault.
    demo = dlomimic.Demonstration.load(path)
    assert demo.n_samples == 999 and demo.t[-1] == pytest.approx(0.999, abs=1e-12)
    assert np.isfinite(demo.arm("left").wrench).all()
    np.testing.assert_array_equal(robot.command["left"], robot.pose["left"])


class ClockedRobot(KinematicRobot):
    """Each step() is WORK s of work on the pacer's fake clock; the one at cycle `hiccup_at` blocks for
    0.3 s (a driver hiccup)."""

    WORK = 0.0002  # [s]
    HICCUP = 0.3  # [s]

    def __init__(self, clock, hiccup_at=None):
        super().__init__()
        self.clock, self.hiccup_at = clock, hiccup_at

    def step(self):
        self.clock.advance(self.HICCUP if self.k == self.hiccup_at else self.WORK)
        super().step()


def test_realtime_paces_every_cycle_to_its_deadline_on_a_fake_clock():
    clock = dlomimic.core.ManualPacerClock()
    robot = ClockedRobot(clock)
    result = run_plan(grasp_plan(), robot, TruthLocator(), params=params(),
                      options=SessionOptions(realtime=True, max_overrun=0.01, clock=clock), scene=SCENE)
    assert result.reason == RunReason.done, result.message
    t = result.pacing
    # Every cycle is paced, and each one ends asleep until its deadline: the clock ends at
    # cycles x period (the look is instant here, and restarts the pacer).
    assert t["cycles"] == robot.calls["step"] == clock.sleeps
    assert clock.now_ns == t["cycles"] * round(PERIOD * 1e9)
    assert t["overruns"] == 0 and t["max_overrun_s"] == 0.0
    assert t["max_cycle_s"] == pytest.approx(ClockedRobot.WORK, abs=1e-15)
    assert t["p99_cycle_s"] == pytest.approx(ClockedRobot.WORK, abs=1e-15)


def test_realtime_overrun_beyond_max_overrun_is_a_robot_fault(tmp_path):
    clock = dlomimic.core.ManualPacerClock()
    path = tmp_path / "overrun.h5"
    result = run_plan(grasp_plan(), ClockedRobot(clock, hiccup_at=200), TruthLocator(), params=params(),
                      options=SessionOptions(realtime=True, max_overrun=0.1, record=path, clock=clock), scene=SCENE)
    assert result.reason == RunReason.robot_fault
    # The 201st cycle took 300 ms of a 1 ms period: 299 ms late.
    assert result.message.startswith("robot fault: deadline overrun of 299.0 ms (max_overrun 100.0 ms) in the "
                                     "cycle ending at t = 0.201 s")
    assert result.pacing["cycles"] == 201 and result.pacing["overruns"] == 1
    assert result.pacing["max_cycle_s"] == pytest.approx(0.3, abs=1e-15)
    assert result.pacing["max_overrun_s"] == pytest.approx(0.299, abs=1e-15)
    # 200 of the 201 cycles (>= 99 %) lie below the 201 us edge of the 200 us bin.
    assert result.pacing["p99_cycle_s"] == pytest.approx(0.000201, abs=1e-15)
    assert dlomimic.Demonstration.load(path).t[-1] == pytest.approx(0.201, abs=1e-12)


def test_without_contact_sensing_the_grasp_is_verified_by_the_gripper_opening(tmp_path):
    robot = KinematicRobot(sense_grasp_point=False)
    result = run_plan(grasp_plan(), robot, TruthLocator(), params=params(), options=SessionOptions(record=tmp_path / "nan.h5"), scene=SCENE)
    assert result.reason == RunReason.done, result.message
    # Recorded as not measured, and the recording loads.
    demo = dlomimic.Demonstration.load(tmp_path / "nan.h5")
    assert np.isnan(demo.arm("left").grasp_point).all() and np.isfinite(demo.arm("left").gripper).all()

    class Elsewhere(TruthLocator):  # perception off by 2 cm: the fingers close on nothing
        def locate(self, arm, spec):
            return np.r_[TUBE_POSITION + [0.02, 0.0, 0.0], spec.grasp_pose[3:]]

    result = run_plan(grasp_plan(), KinematicRobot(sense_grasp_point=False), Elsewhere(), params=params(), scene=SCENE)
    assert result.reason == RunReason.grasp_failed
    # Where it stopped: the first combined state, the left Grasp beside the right Idle.
    assert (result.stop_step, result.stop_state) == (0, "G_l I_r")
    g = TaskRunnerParams().grasp
    assert result.message == (
        "left grasp failed: no grasp point sensed and the gripper opening 0.0000 m is not the tube's "
        f"0.0400 m +- 0.0100 m after {g.close_time + g.verify_time:.2f} s (closed on nothing, or still open)")


class RaisingStateRobot(KinematicRobot):
    def state(self, arm):
        if self.k >= 500:
            raise ValueError("encoder read failed")
        return super().state(arm)


def test_an_exception_in_state_and_a_wrong_return_type_name_the_call():
    result = run_plan(grasp_plan(), RaisingStateRobot(), TruthLocator(), params=params(), scene=SCENE)
    assert result.reason == RunReason.robot_fault
    assert result.message.startswith(
        "robot fault at t = 0.500 s: RobotInterface.state() raised ValueError: encoder read failed")
    # The hold could not read the state: it used the last recorded poses.
    assert "hold their poses" in result.message and "not held" not in result.message

    class WrongType(KinematicRobot):
        def testbed_pose_estimate(self):
            return [0.0, 1.0]

    result = run_plan(grasp_plan(), WrongType(), TruthLocator(), params=params(), scene=SCENE)
    assert result.reason == RunReason.robot_fault
    assert "RobotInterface.testbed_pose_estimate() must return a (7,) pose, got [0.0, 1.0]" in result.message


def test_a_subclass_missing_a_method_is_reported():
    class Incomplete(RobotInterface):
        def __init__(self):
            super().__init__()

    with pytest.raises(dlomimic.RobotError, match=r"^RobotInterface.period\(\) is not implemented by the Python subclass$"):
        Incomplete().period()


def test_bad_arguments_of_run_plan():
    with pytest.raises(dlomimic.ParameterError, match="run_plan: plan must be a dlomimic.core.TaskPlan or a dlomimic.Plan, got str"):
        run_plan("plan.h5", KinematicRobot(), TruthLocator(), scene=SCENE)
    with pytest.raises(dlomimic.ParameterError, match="run_plan: locator must have a locate"):
        run_plan(grasp_plan(), KinematicRobot(), object(), scene=SCENE)
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^SessionOptions.max_overrun must be >= 0 s \(math.inf: never\) or None, got -1$"):
        SessionOptions(max_overrun=-1)
    with pytest.raises(dlomimic.ParameterError, match=r"^SessionOptions.clock must be a dlomimic.core.PacerClock, "
                                                      r"with realtime=True; got ManualPacerClock with realtime=False$"):
        SessionOptions(clock=dlomimic.core.ManualPacerClock())
    with pytest.raises(dlomimic.ParameterError, match=r"^SessionOptions.clock must be a dlomimic.core.PacerClock, "
                                                      r"with realtime=True; got float with realtime=True$"):
        SessionOptions(realtime=True, clock=0.0)
    with pytest.raises(dlomimic.ParameterError,
                       match=r"^run_plan: options must be a dlomimic.execution.session.SessionOptions, got dict$"):
        run_plan(grasp_plan(), KinematicRobot(), TruthLocator(), options={"realtime": True}, scene=SCENE)


class InterruptedRobot(KinematicRobot):
    def step(self):
        if self.k == 300:
            raise KeyboardInterrupt  # what Ctrl-C raises in Python code
        super().step()


def test_ctrl_c_ends_the_session_as_interrupted_with_the_arms_held(tmp_path):
    robot = InterruptedRobot()
    path = tmp_path / "interrupted.h5"
    result = run_plan(grasp_plan(), robot, TruthLocator(), params=params(),
                      options=SessionOptions(record=path), scene=SCENE)
    assert result.reason == RunReason.interrupted
    assert result.message == "interrupted (Ctrl-C) at t = 0.300 s; both arms commanded to hold their poses"
    np.testing.assert_array_equal(robot.command["left"], robot.pose["left"])
    assert dlomimic.Demonstration.load(path).n_samples == 300


def test_ctrl_c_during_a_cpp_robots_loop_is_seen_when_the_chunk_returns():
    """A SIGINT while the C++ loop runs a C++ robot (GIL released): TaskRunner.run checks the
    signals when it returns, run_plan stops the robot."""
    import os
    import signal
    import threading

    from dlomimic.simulation import simulator as sim
    from dlomimic.perception import OracleLocator

    simulator = sim.Simulator()
    simulator.reset()
    # A grasp and a 4 s haptic lift: about 8 s of robot time, seconds of wall time after the SIGINT
    # at 0.3 s even on a fast machine (an Idle-only plan ends as soon as its arms are at rest).
    plan = sim.grasp_and_lift_plan(simulator, duration=4.0)
    robot = sim.SimRobot(simulator)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    result = run_plan(plan, robot, OracleLocator(simulator), params=params(), scene=simulator.params)
    timer.join()
    assert result.reason == RunReason.interrupted, result.message
    assert result.message.startswith("interrupted (Ctrl-C) at t = ")
    for arm in ("left", "right"):
        np.testing.assert_allclose(robot.commanded_pose(arm), robot.state(arm).pose, atol=1e-12)


def test_the_example_drives_a_whole_demonstration_through_a_python_robot(demo_path, tmp_path):
    """examples/02_drive_a_robot.py: a Python RobotInterface wrapping a SimRobot (one cycle of sensor
    latency, F/T noise), looking with VisionLocator(frames=8) (the mean of 8 noisy depth frames),
    runs the whole plan of the session's demonstration and inserts into both constraints, each in
    its own Manipulate (combined states 3 and 8, or the release after each: the judge is sampled
    every 2 s), like the plain execution of the same plan (test_execution.py)."""
    import json
    import subprocess
    import sys

    from conftest import REPO_ROOT

    run = subprocess.run([sys.executable, str(REPO_ROOT / "examples" / "02_drive_a_robot.py"), "--out", str(tmp_path),
                          "--demo", str(demo_path)], capture_output=True, text=True, timeout=1200, cwd=tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    summary = json.loads((tmp_path / "drive_a_robot.json").read_text())
    assert summary["reason"] == "done", summary["message"]
    assert summary["constraint_1"] is True and summary["constraint_1_step"] in (3, 4)
    assert summary["constraint_2"] is True and summary["constraint_2_step"] in (8, 9)
    assert not summary["constraint_1_lost"] and not summary["constraint_2_lost"]
    assert summary["states_reached"] == summary["states_total"]
    assert dlomimic.Demonstration.load(tmp_path / "drive_a_robot.h5").n_samples > 0


def test_robot_bench_figures_are_finite_measurements():
    from dlomimic.benchmarks import robot_figures

    f = robot_figures(cycles=500, sim_cycles=100)
    # Speed is not asserted here (the benchmark prints it); the figures exist and are measurements.
    for key in ("python_robot_us_per_cycle", "sim_robot_direct_us_per_cycle", "sim_robot_wrapped_us_per_cycle"):
        assert math.isfinite(f[key]) and f[key] > 0, key
    assert math.isfinite(f["python_wrapper_cost_us_per_cycle"])


def test_a_session_without_vision_loads_no_opencv_and_its_locator_may_raise_marker_not_found():
    """run_plan with a locator of one's own (no camera) needs neither OpenCV nor SciPy (the
    `vision` extra): a fresh interpreter runs the plan to the end, then a locator raising
    dlomimic.perception.MarkerNotFound (the class the detection raises) ends it with
    `marker_not_found`."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys\n"
            "import test_robot_session as t\n"
            "from dlomimic import run_plan\n"
            "from dlomimic.perception import MarkerNotFound\n"
            "class Blind(t.TruthLocator):\n"
            "    def locate(self, arm, spec):\n"
            "        raise MarkerNotFound('marker0 not visible')\n"
            "done = run_plan(t.grasp_plan(), t.KinematicRobot(), t.TruthLocator(), params=t.params(), scene=t.SCENE)\n"
            "blind = run_plan(t.grasp_plan(), t.KinematicRobot(), Blind(), params=t.params(), scene=t.SCENE)\n"
            "print(done.reason.name, blind.reason.name, blind.message)\n"
            "print(sorted(m for m in ('cv2', 'scipy', 'dlomimic.perception.detection') if m in sys.modules))\n"
            "import dlomimic.perception.detection\n"
            "print(dlomimic.perception.detection.MarkerNotFound is MarkerNotFound)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).parent).stdout
    assert out.splitlines() == [
        f"done marker_not_found left grasp at arc length {ARC:.3f} m: marker0 not visible", "[]", "True"]


class WeighedRobot(KinematicRobot):
    """The kinematic robot with known forces: a held tube weighs 7 N on the left hand, the right
    hand is pushed sideways with 3 N throughout."""

    def state(self, arm):
        s = super().state(arm)
        wrench = np.zeros(6)
        if arm == "left" and self.holding["left"]:
            wrench[2] = -7.0
        if arm == "right":
            wrench[1] = 3.0
        return ArmState(pose=s.pose, wrench=wrench, q=s.q, qd=s.qd, gripper_opening=s.gripper_opening,
                        gripper_command=s.gripper_command, grasp_point=s.grasp_point)


def test_the_result_and_its_trial_line_report_the_force_of_each_primitive_kind():
    from dlomimic.experiments import TrialSpec
    from dlomimic.experiments.cache import record_line
    from dlomimic.experiments.stats import summarize
    from dlomimic.experiments.table2 import format_table2
    from dlomimic.experiments.trials import normalize_result

    result = run_plan(grasp_plan(), WeighedRobot(), TruthLocator(), params=params(), scene=SCENE)
    assert result.reason == RunReason.done, result.message
    # Left: G_l (holding from the close on), M_l, then I_l releases at once (gripper opened in its
    # first cycle: nothing held in any recorded I sample); right: I throughout.
    assert result.peak_force_by_kind == {"left": {"G": 7.0, "S": None, "M": 7.0, "I": 0.0},
                                         "right": {"G": None, "S": None, "M": None, "I": 3.0}}
    assert result.peak_force_total == 7.0 and result.peak_force == 7.0
    # The right hand never holds the tube: no internal force; no safety stop.
    assert result.internal_force_peak is None and result.internal_force_state is None
    assert result.safety_stop is None
    assert result.stop_step is None and result.stop_state is None  # the plan ran to its end
    spec = TrialSpec(demo="d.h5", condition="normal", seed=0, demo_sha256="0" * 64)
    line = json.loads(record_line(spec, normalize_result(result.to_dict(), spec), wall_s=1.0))
    for name in ("peak_force_by_kind", "peak_force_total", "internal_force_peak", "internal_force_time_s",
                 "internal_force_step", "internal_force_state", "safety_stop"):
        assert line["result"][name] == getattr(result, name), name
    summary = summarize("normal", [line["result"] | {"seed": 0}])
    assert summary.peak_force_by_kind_max_n == {"G": 7.0, "S": summary.peak_force_by_kind_max_n["S"], "M": 7.0, "I": 3.0}
    assert math.isnan(summary.peak_force_by_kind_max_n["S"]) and math.isnan(summary.internal_force_max_n)
    assert "| 7.0 / - / 7.0 / 3.0 | - |" in format_table2([summary])


class LateTubeRobot(KinematicRobot):
    """The kinematic robot whose tube is not under the first grasp (the gripper closes on nothing)
    and is there once the arm has backed off for a second look."""

    def __init__(self):
        super().__init__()
        self.tube_there = False

    def step(self):
        super().step()
        if not self.tube_there:
            self.holding = {"left": False, "right": False}


class LateTubeLocator(TruthLocator):
    def __init__(self, robot):
        self.robot, self.looks = robot, 0

    def locate(self, arm, spec):
        self.looks += 1
        self.robot.tube_there = self.looks > 1  # the second look finds it
        return super().locate(arm, spec)


def test_a_failed_grasp_is_retried_after_a_new_look_and_each_retry_is_in_the_result(tmp_path):
    robot = LateTubeRobot()
    p = params()
    p.grasp_retries = 1
    path = tmp_path / "retry.h5"
    result = run_plan(grasp_plan(), robot, LateTubeLocator(robot), params=p,
                      options=SessionOptions(record=path), scene=SCENE)
    assert result.reason == RunReason.done, result.message
    assert [g.get("attempt", 0) for g in result.grasps] == [0, 1]
    assert result.grasps[1]["after"].startswith("left grasp failed: the gripper closed on nothing")
    assert result.grasps[1]["time"] > result.grasps[0]["time"]
    # The recording holds the result with both grasps.
    import h5py

    with h5py.File(path, "r") as f:
        assert json.loads(f["execution"].attrs["result"])["grasps"][1]["attempt"] == 1
    # Without retries (the default, the paper's single try) the same run stops at the first failure.
    robot = LateTubeRobot()
    once = run_plan(grasp_plan(), robot, LateTubeLocator(robot), params=params(), scene=SCENE)
    assert once.reason == RunReason.grasp_failed and len(once.grasps) == 1
    with pytest.raises(dlomimic.ParameterError, match=r"^ControlOptions.grasp_retries must be an int >= 0 or None, got -1$"):
        dlomimic.ControlOptions(grasp_retries=-1)
