"""`dlomimic bench robot`: the Python cost per control cycle of a `RobotInterface` written in
Python, alone and wrapped around the SimRobot."""
from __future__ import annotations

import time


def robot_figures(cycles: int = 20000, sim_cycles: int = 3000) -> dict:
    """The Python cost per control cycle of a Python `RobotInterface`, two ways:

    - a do-nothing Python robot (returns a prebuilt ArmState, counts steps) under the TaskRunner
      running a Manipulate: the whole cycle is the ~10 calls into Python (GIL, arguments, ArmState
      conversion) plus the runner's own few microseconds;
    - the SimRobot driven directly vs through a pass-through Python wrapper (every call forwarded,
      a fresh ArmState per arm per cycle, like examples/02_drive_a_robot.py): the difference is
      what wrapping a vendor SDK in Python costs on top of the SDK itself."""

    import numpy as np

    from ..simulation import simulator as sim
    from .._core import ArmState, IdleSpec, ManipulateSpec, RobotInterface, TaskPlan, TaskRunner, TaskRunnerParams, Trajectory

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
