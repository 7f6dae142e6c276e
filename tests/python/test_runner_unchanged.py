"""The TaskRunner's behaviour is pinned down on a robot without physics: every recorded cycle of a
plan over all four primitive kinds (a Grasp with a carry, a moving Support while the other arm
grasps, a Manipulate against a pose-dependent wrench, Idle) and the haptic primitive's log hash to
the values recorded on commit 6f61183 (before the primitive specs became one type per kind, issue
12), with the admittance and with the replay baseline. A refactoring of the execution layer must
keep them; an intended change of its behaviour re-records them and says so in its commit
(`.venv/bin/python tests/python/test_runner_unchanged.py` prints the values).

Unlike test_execution.py's test_execute_is_unchanged_on_seed_0 (run_plan against the loop it
replaced, both on today's TaskRunner), this catches a change inside the C++ runner; it needs
neither MuJoCo nor a demonstration, so physics or scene changes elsewhere do not move it."""
import hashlib

import numpy as np

import dlomimic
from dlomimic import ArmState, RobotInterface, RunReason
from dlomimic.core import TaskPlan, TaskRunner, TaskRunnerParams, Trajectory

Q = np.array([1.0, 0.0, 0.0, 0.0])
TUBE = np.array([0.5, 0.1, 0.05])

#: Recorded on 6f61183 (dlomimic.PrimitiveSpec) with /work/main's build, identical after issue 12.
EXPECTED = {
    False: {"cycles": 34362, "step_start_times": [0.0, 0.001, 10.238, 21.508, 26.316],
            "sha256": "30582fac7d462ec4afa8807bdc587917b770a05430b3402b62b16562ebb2ea59"},
    True: {"cycles": 33684, "step_start_times": [0.0, 0.001, 10.238, 21.508, 26.316],
           "sha256": "f7baddd1a70782700ca246ddf4b6171d5a28b1a7d88fc80839186946d1fc2e60"},
}


def pose(x, y, z):
    return np.r_[x, y, z, Q]


class SpringRobot(RobotInterface):
    """Kinematic (the pose is the command), a closed gripper near TUBE holds it until it opens;
    the wrench depends on the pose: a floor at z = 6 cm, a spring along x, a ripple along y."""

    def __init__(self):
        super().__init__()
        self.k = 0
        self.pose = {"left": pose(0.4, 0.0, 0.3), "right": pose(0.4, -0.3, 0.3)}
        self.command = {arm: p.copy() for arm, p in self.pose.items()}
        self.grip = {"left": 0.0, "right": 0.0}
        self.holding = {"left": False, "right": False}

    def time(self):
        return self.k * 0.001

    def period(self):
        return 0.001

    def state(self, arm):
        p = self.pose[arm]
        f = np.zeros(6)
        f[0] = -150.0 * (p[0] - 0.5)
        f[1] = 30.0 * np.sin(7.0 * p[1])
        f[2] = 400.0 * max(0.0, 0.06 - p[2])
        return ArmState(pose=p, wrench=f, q=np.zeros(7), qd=np.zeros(7),
                        gripper_opening=0.04 if self.holding[arm] else 0.07, gripper_command=self.grip[arm],
                        grasp_point=0.25 if self.holding[arm] else 0.0)

    def testbed_pose_estimate(self):
        return [0.7, 0.0, 0.72, 1.0, 0.0, 0.0, 0.0]

    def command_pose(self, arm, p):
        self.command[arm] = np.array(p, float)

    def command_gripper(self, arm, force):
        self.grip[arm] = force

    def step(self):
        self.k += 1
        for arm in self.pose:
            self.pose[arm] = self.command[arm].copy()
            near = np.linalg.norm(self.pose[arm][:3] - TUBE) < 0.005
            self.holding[arm] = self.grip[arm] > 0.0 and (self.holding[arm] or near)

    def fault(self):
        return ""


def every_kind_plan() -> TaskPlan:
    plan = TaskPlan()
    n = 1501
    poses = np.tile(pose(0.5, 0.1, 0.05), (n, 1))
    poses[:, 1] += np.linspace(0, 0.1, n)
    poses[:, 2] += np.linspace(0, 0.03, n)
    wrenches = np.zeros((n, 6))
    wrenches[:, 2] = 5.0
    chunk = plan.add_chunk(Trajectory(poses, wrenches, 0.001))
    rest_l, rest_r = dlomimic.core.IdleSpec(rest=pose(0.4, 0.0, 0.3)), dlomimic.core.IdleSpec(rest=pose(0.4, -0.3, 0.3))
    plan.add_step(0, 1, rest_l, rest_r)
    plan.add_step(1, 2, dlomimic.core.GraspSpec(grasp_pose=pose(0.49, 0.12, 0.05), arc_length=0.25,
                                           carry_to=pose(0.59, 0.12, 0.15)), rest_r)
    plan.add_step(2, 3, dlomimic.core.SupportSpec(motion_start=pose(0.59, 0.12, 0.15), motion_end=pose(0.59, 0.22, 0.20)),
                  dlomimic.core.GraspSpec(grasp_pose=pose(0.5, 0.1, 0.05), arc_length=0.25))
    plan.add_step(3, 4, rest_l, dlomimic.core.ManipulateSpec(chunk=chunk))
    plan.add_step(4, 5, rest_l, rest_r)
    return plan


def fingerprint(replay: bool) -> dict:
    params = TaskRunnerParams()
    params.block_capacity = 100000
    params.replay = replay
    runner = TaskRunner(SpringRobot(), every_kind_plan(), params)
    digest = hashlib.sha256()

    def drain():
        block = runner.block()
        runner.clear_block()
        for name in sorted(block):
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(block[name], float).tobytes())

    reason = runner.run(10**7)
    while reason in (RunReason.need_grasp_target, RunReason.block_full):
        if reason == RunReason.need_grasp_target:
            runner.set_grasp_target(runner.pending_grasp_arm, pose(0.5, 0.1, 0.05))
        drain()
        reason = runner.run(10**7)
    drain()
    log = runner.haptic_log(0)
    for name in sorted(log):
        digest.update(np.ascontiguousarray(log[name], float).tobytes())
    assert reason == RunReason.done, runner.message
    return {"cycles": runner.cycles, "step_start_times": list(runner.step_start_times), "sha256": digest.hexdigest()}


def test_the_runner_records_the_same_cycles_as_before_with_the_admittance():
    assert fingerprint(False) == EXPECTED[False]


def test_the_runner_records_the_same_cycles_as_before_with_the_replay_baseline():
    assert fingerprint(True) == EXPECTED[True]


if __name__ == "__main__":
    print({replay: fingerprint(replay) for replay in (False, True)})
