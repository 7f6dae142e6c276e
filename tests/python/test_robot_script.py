"""The README's robot script, run verbatim: a plan extracted from a demonstration does the whole
task on a Python robot that is not the simulator's own (one cycle of sensor latency, force/torque
noise, no grasp point measured), with no other configuration."""
from __future__ import annotations

import os
import re

import numpy as np

import dlomimic
from dlomimic.simulation import simulator as sim

from conftest import REPO_ROOT

ARMS = ("left", "right")


def readme_script() -> str:
    text = (REPO_ROOT / "README.md").read_text()
    match = re.search(r"<!-- robot-script -->\n```python\n(.*?)```", text, re.S)
    assert match, "README.md has no <!-- robot-script --> block"
    return match.group(1)


class LaggyNoisyRobot(dlomimic.RobotInterface):
    """A vendor driver's shape: the state is one control cycle old, the F/T reading has Gaussian
    noise (0.3 N, 0.01 Nm), and the grasp point on the tube is not measured (NaN)."""

    def __init__(self, inner, seed: int = 0):
        super().__init__()
        self.inner = inner
        self.rng = np.random.default_rng(seed)
        self.noise = np.r_[np.full(3, 0.3), np.full(3, 0.01)]
        self.delayed = {arm: self.read(arm) for arm in ARMS}

    def read(self, arm):
        s = self.inner.state(arm)
        return dlomimic.ArmState(pose=s.pose, wrench=s.wrench + self.rng.normal(0.0, self.noise), q=s.q, qd=s.qd,
                                 gripper_opening=s.gripper_opening, gripper_command=s.gripper_command)

    def time(self):
        return self.inner.time()

    def period(self):
        return self.inner.period()

    def state(self, arm):
        return self.delayed[arm]

    def testbed_pose_estimate(self):
        return self.inner.testbed_pose_estimate()

    def command_pose(self, arm, pose):
        self.inner.command_pose(arm, pose)

    def command_gripper(self, arm, force):
        self.inner.command_gripper(arm, force)

    def step(self):
        sensed = {arm: self.read(arm) for arm in ARMS}
        status = self.inner.step()
        self.delayed = sensed
        return status

    def fault(self):
        return self.inner.fault()


def test_the_readme_robot_script_is_short():
    lines = [line for line in readme_script().splitlines() if line.strip()]
    assert len(lines) <= 15, lines


def test_the_readme_robot_script_inserts_both_constraints(demo_path, tmp_path, monkeypatch):
    demo = dlomimic.Demonstration.load(demo_path)
    simulator = sim.Simulator(sim.SceneParams.from_dict(demo.scene))
    simulator.reset()
    robot = LaggyNoisyRobot(sim.SimRobot(simulator, seed=0))
    assert np.isnan(robot.state("left").grasp_point)
    camera = sim.SimCamera(simulator, depth_noise=0.0, seed=0)
    os.symlink(demo_path, tmp_path / "demo.h5")
    monkeypatch.chdir(tmp_path)
    namespace = {"MyRobot": lambda: robot, "MyCamera": lambda: camera}
    exec(compile(readme_script(), "README.md robot-script", "exec"), namespace)
    result = namespace["result"]
    assert result.reason == dlomimic.RunReason.done, result.message
    assert result.states_reached == result.states_total == len(namespace["plan"].segments)
    # The judge is the simulator's own geometric criterion, asked after the session.
    assert tuple(bool(c) for c in simulator.constraint_status()) == (True, True)
    # Every grasp of the plan was looked for and carried out.
    grasps = sum(1 for arm in ARMS for step in getattr(namespace["plan"], arm) if step.primitive == "G")
    assert len(result.grasps) == grasps
    recorded = dlomimic.Demonstration.load(tmp_path / "run.h5")
    assert abs((recorded.t[-1] - recorded.t[0]) - result.time_s) <= 1.5e-3
    # The recorded base pose is the scene's, where the demonstration stood.
    yaw = demo.scene["base_yaw"]
    np.testing.assert_allclose(recorded.base_pose[0], [demo.scene["base_x"], demo.scene["base_y"], 0.0,
                                                        np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)], atol=1e-12)
