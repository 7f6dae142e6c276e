"""A robot in another process (dlomimic.remote, `dlomimic robot serve`): a short plan through the
protocol in real time, the wire layout both sides agree on, the server's watchdog, and the robot
faults. Each fault ends the session with `robot_fault` within the client's timeout, both arms
commanded to hold, the recording loadable up to the fault."""
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import dlomimic
from dlomimic import ArmState, RobotInterface, RunReason, run_plan
from dlomimic.simulation import simulator as sim
from dlomimic.core import IdleSpec, TaskPlan
from dlomimic.remote import RemoteCamera, RemoteRobot
from dlomimic.remote import protocol as p
from dlomimic.remote.simulation import client_params
from dlomimic.perception import VisionLocator

from remote_helpers import DemonstratedGrasp, DoubleServer, RawClient, Server, error_text, scene_demonstration

ARMS = ("left", "right")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    path = scene_demonstration(tmp_path_factory.mktemp("remote") / "scene.h5")
    return path, dlomimic.Demonstration.load(path)


@pytest.fixture(scope="module")
def lift_plan():
    """The grasp-and-lift plan on the unperturbed default scene (the client's own copy of it)."""
    simulator = sim.Simulator(sim.SceneParams())
    simulator.reset()
    return sim.grasp_and_lift_plan(simulator, duration=1.0)


@pytest.fixture
def server(demo):
    s = Server(demo[0], "--no-perturbation")
    yield s
    s.stop()


def held_where_it_is(robot):
    """The client's last commands are the hold at the last state it received."""
    for arm in ARMS:
        np.testing.assert_allclose(robot.commanded_pose(arm), robot.state(arm).pose, atol=1e-12)


def recorded_up_to_the_fault(path, robot):
    recorded = dlomimic.Demonstration.load(path)
    assert len(recorded.t) == robot.cycle  # every answered cycle, not the one that failed
    assert recorded.t[-1] == pytest.approx(robot.time(), abs=1e-9)
    return recorded


# ---- the wire -----------------------------------------------------------------------------------
class FixedRobot(RobotInterface):
    """A Python robot with distinct numbers in every field; records the commands it gets."""

    def __init__(self):
        super().__init__()
        self.commands = {}
        self.steps = 0

    def time(self):
        return 1.25

    def period(self):
        return 0.001

    def state(self, arm):
        k = 0.0 if arm == "left" else 100.0
        return ArmState(pose=np.r_[k + 1, k + 2, k + 3, 0.0, 1.0, 0.0, 0.0], wrench=k + np.arange(6.0),
                        q=k + 10 + np.arange(7.0), qd=k + 20 + np.arange(7.0), gripper_opening=k + 0.5,
                        gripper_command=k + 0.25, grasp_point=math.nan)

    def testbed_pose_estimate(self):
        return np.r_[7.0, 8.0, 9.0, 1.0, 0.0, 0.0, 0.0]

    def command_pose(self, arm, pose):
        self.commands[arm] = np.asarray(pose).copy()

    def command_gripper(self, arm, force):
        self.commands[arm + "/gripper"] = force

    def step(self):
        self.steps += 1
        return dlomimic.core.Status.SafetyStop

    def fault(self):
        return "left arm stopped: 60.0 N"


def test_the_cpp_packing_and_the_python_layouts_agree():
    from dlomimic._core import remote

    assert (remote.HEADER_SIZE, remote.COMMAND_SIZE, remote.STATE_SIZE, remote.HELLO_INFO_SIZE, remote.STATUS_SIZE,
            remote.CAPTURE_INFO_SIZE) == (p.HEADER.size, p.COMMANDS.size, p.STATE.size, p.HELLO_INFO.size,
                                          p.STATUS_BLOCK.size, p.CAPTURE_INFO.size)
    robot = FixedRobot()
    commands = np.r_[0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0, 40.0, 0.4, 0.5, 0.6, 0.0, 0.0, 1.0, 0.0, 0.0]
    block = remote.serve_step(robot, p.COMMANDS.pack(*commands))
    np.testing.assert_array_equal(robot.commands["left"], commands[:7])
    np.testing.assert_array_equal(robot.commands["right"], commands[8:15])
    assert (robot.commands["left/gripper"], robot.commands["right/gripper"], robot.steps) == (40.0, 0.0, 1)
    state = p.parse_state(block)
    assert state["status"] == int(dlomimic.core.Status.SafetyStop)
    assert state["fault"] == "left arm stopped: 60.0 N" and state["time"] == 1.25 and state["server_step_s"] >= 0
    for arm in ARMS:
        expected = robot.state(arm)
        for name in ("pose", "wrench", "q", "qd"):
            np.testing.assert_array_equal(state[arm][name], getattr(expected, name))
        assert state[arm]["gripper_opening"] == expected.gripper_opening
        assert state[arm]["gripper_command"] == expected.gripper_command
        assert math.isnan(state[arm]["grasp_point"])
    np.testing.assert_array_equal(state["testbed"], robot.testbed_pose_estimate())
    # Python packs what C++ packs (the test double's replies are the real layout)
    assert p.state_block(1.25, [{n: getattr(robot.state(a), n) for n, _ in p.ARM_FIELDS} for a in ARMS],
                         robot.testbed_pose_estimate(), status=state["status"], fault=state["fault"],
                         server_step_s=state["server_step_s"]) == block
    with pytest.raises(dlomimic.ParameterError, match="128 bytes"):
        remote.serve_step(robot, b"\0" * 8)


def test_no_server_is_a_robot_error_naming_the_address_and_bad_timeouts_are_parameter_errors():
    with pytest.raises(dlomimic.RobotError, match=r"no robot server answered at tcp://127.0.0.1:9 within 0.2 s"):
        RemoteRobot("tcp://127.0.0.1:9", connect_timeout_s=0.2)
    with pytest.raises(dlomimic.ParameterError, match="timeout_s"):
        RemoteRobot("tcp://127.0.0.1:9", timeout_s=0.0)
    with pytest.raises(dlomimic.ParameterError, match="connect"):
        RemoteRobot("nonsense://x", connect_timeout_s=0.2)


# ---- a whole short plan ---------------------------------------------------------------------------
def test_a_grasp_and_lift_runs_through_robot_serve_in_real_time_with_vision(demo, server, lift_plan, tmp_path):
    path, recording = demo
    with RemoteRobot(server.address, timeout_s=1.0) as robot:
        assert robot.lockstep and robot.period() == pytest.approx(0.001)
        camera = RemoteCamera(server.address)
        scene = sim.SceneParams()
        locator = VisionLocator(camera, scene.markers, tube_radius=scene.tube_radius)
        params = client_params(recording)
        params.timeout = 30.0
        result = run_plan(lift_plan, robot, locator, params=params, judge=robot.constraint_status, scene=scene.to_dict(),
                          options=dlomimic.SessionOptions(realtime=True, record=tmp_path / "lift.h5"))
        camera.close()
    assert result.reason == RunReason.done, result.message
    assert result.states_reached == result.states_total == 3
    assert [g["perception"] for g in result.grasps] == ["vision"]
    assert result.pacing["cycles"] == robot.cycle  # every cycle paced, each one request and reply
    assert result.pacing["max_overrun_s"] < math.inf
    assert result.constraint_1 is False and result.constraint_2 is False  # a lift inserts nothing
    lifted = dlomimic.Demonstration.load(tmp_path / "lift.h5")
    assert lifted.left.gripper_command.max() > 0  # it closed on the tube ...
    # ... held it without a break through the 1 s lift, and the hand rose while holding it
    holding = np.flatnonzero(lifted.left.grasp_point > 0)
    assert holding.size >= 1000 and np.all(np.diff(holding) == 1)
    z = lifted.left.pose[holding, 2]
    assert z[-1] - z[0] > 0.005
    assert robot.ended and robot.end_reason == "held by the client"


def test_the_remote_robot_is_the_in_process_robot_bit_for_bit(demo, server, lift_plan, tmp_path):
    """Lockstep: the same commands give the same simulation, and the wire carries every double
    exactly, so 3 s of the lift plan recorded through the protocol equal those of SimRobot."""
    from dlomimic.perception import OracleLocator

    params = client_params(demo[1])
    params.timeout = 3.0
    robot = RemoteRobot(server.address, timeout_s=5.0)
    remote = run_plan(lift_plan, robot, DemonstratedGrasp(), params=params,
                      options=dlomimic.SessionOptions(record=tmp_path / "remote.h5"), scene=sim.SceneParams())
    robot.hold()
    simulator = sim.Simulator(sim.SceneParams())
    simulator.reset()
    local = run_plan(lift_plan, sim.SimRobot(simulator, testbed_noise=0.0, seed=0), DemonstratedGrasp(), params=params,
                     options=dlomimic.SessionOptions(record=tmp_path / "local.h5"), scene=sim.SceneParams())
    assert remote.reason == local.reason == RunReason.timeout
    a, b = (dlomimic.Demonstration.load(tmp_path / name) for name in ("remote.h5", "local.h5"))
    assert len(a.t) == len(b.t) == robot.cycle
    for arm in ARMS:
        for name in ("pose", "wrench", "gripper", "grasp_point", "joint_positions"):
            np.testing.assert_array_equal(getattr(getattr(a, arm), name), getattr(getattr(b, arm), name))


# ---- the server's watchdog --------------------------------------------------------------------------
def test_the_server_holds_both_arms_when_no_step_arrives_within_its_timeout(demo):
    server = Server(demo[0], "--no-perturbation", "--hold-timeout", "0.1")
    client = RawClient(server.address)
    try:
        h, state = client.hello()
        target = state["left"]["pose"] + np.r_[0.0, 0.0, 0.05, 0, 0, 0, 0]
        for cycle in range(1, 21):  # moving the left arm up: its command is ahead of its pose
            step = p.COMMANDS.pack(*target, 0.0, *state["right"]["pose"], 0.0)
            rh, body = client.request(p.header(p.STEP, h.session, cycle) + step)
            assert rh.type == p.STEP and rh.cycle == cycle
        last = p.parse_state(body)
        time.sleep(0.3)
        status = client.status()
        assert status["held"] and not status["active"]
        for arm in ARMS:  # lockstep: nothing moved since the last reply, the hold is where the arm was
            np.testing.assert_allclose(status[arm], last[arm]["pose"], atol=1e-12)
        rh, body = client.request(p.header(p.STEP, h.session, 21) + step)
        assert rh.type == p.ERROR and "no STEP within the server's hold timeout of 100 ms" in error_text(body)
    finally:
        client.close()
        server.stop()


# ---- robot faults ----------------------------------------------------------------------------------------
def when_cycle(robot, cycle, action):
    """Runs action() in a thread once the robot has completed `cycle` cycles; returns the thread
    and a dict receiving the time.monotonic() of the action."""
    done = {}

    def watch():
        while robot.cycle < cycle and not robot.ended:
            time.sleep(0.002)
        done["t"] = time.monotonic()
        action()

    thread = threading.Thread(target=watch, daemon=True)
    thread.start()
    return thread, done


def run_lift(robot, lift_plan, recording, tmp_path, locator=None):
    params = client_params(recording)
    params.timeout = 30.0
    return run_plan(lift_plan, robot, locator or DemonstratedGrasp(), params=params, judge=robot.constraint_status,
                    options=dlomimic.SessionOptions(record=tmp_path / "fault.h5"), scene=sim.SceneParams())


def test_a_server_killed_mid_session_is_a_robot_fault_within_the_timeout(demo, server, lift_plan, tmp_path):
    robot = RemoteRobot(server.address, timeout_s=0.2)
    thread, killed = when_cycle(robot, 300, lambda: os.kill(server.pid, signal.SIGKILL))
    result = run_lift(robot, lift_plan, demo[1], tmp_path)
    thread.join()
    assert result.reason == RunReason.robot_fault
    assert "no reply to cycle" in result.message and "within 200 ms" in result.message
    assert "both arms commanded to hold" in result.message
    assert robot.ended_at - killed["t"] <= 0.2 + 0.1  # the timeout, and the scheduler's slack
    assert result.constraint_1 is None  # the judge is gone with the server
    held_where_it_is(robot)
    recorded_up_to_the_fault(tmp_path / "fault.h5", robot)


def test_a_server_stopped_for_100_ms_ends_the_session_and_its_late_reply_is_never_applied(demo, server, lift_plan,
                                                                                            tmp_path):
    robot = RemoteRobot(server.address, timeout_s=0.03)

    def pause():
        os.kill(server.pid, signal.SIGSTOP)
        time.sleep(0.1)
        os.kill(server.pid, signal.SIGCONT)

    thread, stopped = when_cycle(robot, 300, pause)
    result = run_lift(robot, lift_plan, demo[1], tmp_path)
    thread.join()
    assert result.reason == RunReason.robot_fault and "no reply to cycle" in result.message
    assert robot.ended_at - stopped["t"] <= 0.03 + 0.1
    recorded = recorded_up_to_the_fault(tmp_path / "fault.h5", robot)
    last_cycle, last_state = robot.cycle, robot.state("left").pose
    time.sleep(0.2)  # the server is running again: its late reply has arrived by now
    with pytest.raises(dlomimic.RobotError, match="session has ended"):
        robot.step()
    assert robot.cycle == last_cycle and np.array_equal(robot.state("left").pose, last_state)
    np.testing.assert_array_equal(recorded.left.pose[-1], last_state)
    held_where_it_is(robot)
    client = RawClient(server.address)  # the server got the client's HOLD after the late step
    status = client.status()
    _, now = client.hello()
    client.close()
    assert status["held"] and not status["active"]
    for arm in ARMS:
        np.testing.assert_allclose(status[arm], now[arm]["pose"], atol=1e-12)


def test_a_server_restarted_under_a_running_client_is_refused(demo, lift_plan, tmp_path):
    first = Server(demo[0], "--no-perturbation")
    servers = [first]

    def restart(arm, spec):  # while the client looks: the robot's controller reboots
        first.process.kill()
        first.process.wait()
        servers.append(Server(demo[0], "--no-perturbation", address=first.address))

    try:
        robot = RemoteRobot(first.address, timeout_s=5.0)
        session = robot.session
        result = run_lift(robot, lift_plan, demo[1], tmp_path, locator=DemonstratedGrasp(during=restart))
    finally:
        for s in servers:
            s.stop()
    assert result.reason == RunReason.robot_fault
    assert f"unknown session {session}" in result.message and "restarted" in result.message
    held_where_it_is(robot)
    recorded_up_to_the_fault(tmp_path / "fault.h5", robot)


def idle_plan(seconds=1.0):
    """Both arms move 0.1 m up to their rest poses over `seconds` (the double starts 0.1 m lower)."""
    rest = {"left": np.r_[0.4, 0.2, 0.4, 1.0, 0.0, 0.0, 0.0], "right": np.r_[0.4, -0.2, 0.4, 1.0, 0.0, 0.0, 0.0]}
    plan = TaskPlan()
    plan.add_step(0.0, seconds, IdleSpec(rest=rest["left"]), IdleSpec(rest=rest["right"]))
    return plan


def on_double(double, tmp_path=None, realtime=False, seconds=1.0):
    """Runs the idle plan on a RemoteRobot of the test double; returns (robot, result)."""
    double.start()
    try:
        robot = RemoteRobot(double.address, timeout_s=1.0)
        result = run_plan(idle_plan(seconds), robot, DemonstratedGrasp(),
                          options=dlomimic.SessionOptions(realtime=realtime, record=None if tmp_path is None else tmp_path / "fault.h5"),
                          scene=sim.SceneParams())
    finally:
        double.stop()
    return robot, result


def older(cycle, reply):
    return p.header(p.STEP, 1234, cycle - 1) + reply[p.HEADER.size:] if cycle == 50 else reply


def newer(cycle, reply):
    return p.header(p.STEP, 1234, cycle + 1) + reply[p.HEADER.size:] if cycle == 50 else reply


def other_session(cycle, reply):
    return p.header(p.STEP, 99, cycle) + reply[p.HEADER.size:] if cycle == 50 else reply


@pytest.mark.parametrize("misbehave, text", [
    (older, "reply for cycle 49 to the STEP of cycle 50"),
    (newer, "reply for cycle 51 to the STEP of cycle 50"),
    (other_session, "another session (99, this is 1234)"),
])
def test_a_reply_of_another_cycle_or_session_is_refused(misbehave, text, tmp_path):
    double = DoubleServer(misbehave)
    robot, result = on_double(double, tmp_path)
    assert result.reason == RunReason.robot_fault and text in result.message
    assert robot.cycle == 49
    held_where_it_is(robot)
    assert double.received[-1] == p.HOLD
    recorded_up_to_the_fault(tmp_path / "fault.h5", robot)


def test_a_duplicated_reply_is_refused_as_the_answer_to_the_next_cycle(tmp_path):
    class Duplicating(DoubleServer):
        def run(self):  # cycle 50's reply is sent twice
            self.misbehave = lambda cycle, reply: reply
            original = self.socket.send_multipart

            def send(frames):
                original(frames)
                h = p.parse_header(frames[1])
                if h.type == p.STEP and h.cycle == 50:
                    original(frames)

            self.socket.send_multipart = send
            super().run()

    double = Duplicating()
    robot, result = on_double(double, tmp_path)
    assert result.reason == RunReason.robot_fault and "reply for cycle 50 to the STEP of cycle 51" in result.message
    assert robot.cycle == 50
    recorded_up_to_the_fault(tmp_path / "fault.h5", robot)


def test_a_nan_in_a_served_wrench_is_a_robot_fault_with_the_arms_held(tmp_path):
    def nan_wrench(cycle, reply):
        if cycle != 50:
            return reply
        state = p.parse_state(reply[p.HEADER.size:])
        state["right"]["wrench"] = np.r_[0.0, math.nan, 0.0, 0.0, 0.0, 0.0]
        return reply[:p.HEADER.size] + p.state_block(state["time"], [state["left"], state["right"]], state["testbed"])

    double = DoubleServer(nan_wrench)
    robot, result = on_double(double, tmp_path)
    assert result.reason == RunReason.robot_fault and "wrench" in result.message
    assert "both arms commanded to hold" in result.message
    assert double.received[-1] == p.HOLD  # the hold was sent to the server at once
    recorded = dlomimic.Demonstration.load(tmp_path / "fault.h5")
    assert len(recorded.t) == 49  # the NaN cycle is not recorded
    held_where_it_is(robot)  # the pose of the NaN cycle is finite: the arms hold there


@pytest.mark.parametrize("lockstep", [True, False])
def test_the_overrun_policy_lets_a_lockstep_robot_wait_and_stops_any_other(lockstep):
    """One reply 30 ms late: a robot in lockstep (a simulator) waits for it, any other robot has
    moved on without its controller and stops (dlomimic.execution.overrun_policy)."""
    from dlomimic.execution.overrun_policy import DEFAULT_MAX_OVERRUN, max_overrun_for

    def late(cycle, reply):
        if cycle == 300:
            time.sleep(0.03)
        return reply

    robot, result = on_double(DoubleServer(late, lockstep=lockstep), realtime=True, seconds=0.5)
    assert robot.lockstep is lockstep
    assert max_overrun_for(robot) == (math.inf if lockstep else DEFAULT_MAX_OVERRUN)
    if lockstep:
        assert result.reason == RunReason.done and result.pacing["max_overrun_s"] >= 0.03 - 0.001
    else:  # at the late reply, or at an earlier pause of this machine over 10 ms
        assert result.reason == RunReason.robot_fault and "deadline overrun" in result.message
        assert "(max_overrun 10.0 ms)" in result.message
    assert max_overrun_for(sim.SimRobot(sim.Simulator(sim.SceneParams()))) == math.inf


def test_the_bench_attributes_each_late_cycle_to_the_part_that_took_longest():
    """A synthetic paced trace (1 ms period; 300 us round trip of which 200 us server step, 5 us
    of client compute): one cycle with a 3 ms server step, one with 3 ms more transport, one with
    3 ms of client compute, one inside a 5 ms pause of the machine."""
    from dlomimic.remote.bench import _attribute

    n, period = 200, 0.001
    call = np.zeros(n)
    sent, received, server = np.zeros(n), np.zeros(n), np.full(n, 200e-6)
    t = 0.0
    extra = {50: ("server", 3e-3), 100: ("transport", 3e-3), 150: ("client", 3e-3), 175: ("pause", 3e-3)}
    for k in range(n):
        kind, dt = extra.get(k, (None, 0.0))
        call[k] = t + 5e-6 + (dt if kind in ("client", "pause") else 0.0)
        sent[k] = call[k] + 1e-6
        server[k] += dt if kind == "server" else 0.0
        received[k] = sent[k] + 300e-6 + (dt if kind in ("server", "transport") else 0.0)
        t = max(t + period, received[k] + 1e-6)  # the pacer: the next deadline, or at once when late
    pauses = np.array([[call[175] - 4e-3, call[175] + 1e-3]])
    out = _attribute(np.column_stack([call, sent, received, server]), period, pauses, [], 5e-6)
    assert out["late_server_step"] == 1 and out["late_transport"] == 1
    assert out["late_client_compute"] == 1 and out["late_machine_pause"] == 1
    assert out["late_cycles"] == 4
