"""Drive a robot from Python: a `dlomimic.RobotInterface` subclass runs a whole plan.

`LaggyNoisyRobot` is what a wrapper around a vendor SDK looks like. Here the "SDK" is the simulated
robot (`dlomimic.simulation.SimRobot`), and the wrapper adds two things a real driver brings: the state it
reports is one control cycle old (sensor latency), and the force/torque reading has Gaussian noise
(0.3 N, 0.01 Nm). `dlomimic.run_plan` runs the plan extracted from a demonstration on it:
C++ TaskRunner at 1 kHz, look-and-move vision with the simulated head camera, the recording, and the
simulator's constraint check as the judge. At the end it prints the result and the wall time per
control cycle, simulation included (the wrapper's own Python cost is measured on its own in
`dlomimic bench robot`).

The camera is the simulated head camera (2 mm depth noise, as in the experiments), and the
locator averages the depth of 8 frames per look (`VisionLocator(..., frames=8)`: the robot stands
still while it looks). It matters on the offset layout: from one frame the marker-only tube axis
at the marker comes out 1.5-3.5 degrees off (8 seeds at the first look; 0.1-0.9 degrees from 8
frames), the grasp is turned by that much, and the second insertion then misses constraint 2,
with or without the wrapper (the unwrapped SimRobot on camera seeds 0, 1 and 2 as well).
`VisionLocator`'s default, the tube-refined axis (`axis="tube"`), refines the axis by the bare tube
beside the marker and gets as close from one frame (docs/results.md, "Perception"). The latency and the F/T noise do not change the
outcome: with a noise-free camera the wrapped robot inserts into both constraints like the plain
execution.

    python examples/02_drive_a_robot.py [--out DIR] [--quick] [--demo demo.h5]
        [--axis tube|marker] [--frames N] [--camera-seed S]

--demo: the demonstration to execute (default: record one with the virtual operator, seed 0, into
DIR/demo.h5, about two minutes). --quick: a short grasp-and-lift plan on the default scene instead.
--axis, --frames: VisionLocator's estimator and depth frames per look (default tube, 8);
the tube-refined axis also locates a half-hidden marker (marker_width). --camera-seed: the camera's noise seed.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic.perception import AXIS_ESTIMATORS, VisionLocator

ARMS = ("left", "right")
FORCE_NOISE = 0.3    # std of the force noise [N]
TORQUE_NOISE = 0.01  # std of the torque noise [Nm]


class LaggyNoisyRobot(dlomimic.RobotInterface):
    """Another robot with one cycle of sensor latency and force/torque noise added."""

    def __init__(self, inner, seed: int = 0):
        super().__init__()  # required: it creates the C++ side of the interface
        self.inner = inner
        self.rng = np.random.default_rng(seed)
        self.noise = np.r_[np.full(3, FORCE_NOISE), np.full(3, TORQUE_NOISE)]
        self.delayed = {arm: self.read(arm) for arm in ARMS}  # what the robot reports this cycle

    def read(self, arm: str) -> dlomimic.ArmState:
        s = self.inner.state(arm)
        return dlomimic.ArmState(pose=s.pose, wrench=s.wrench + self.rng.normal(0.0, self.noise),
                                 q=s.q, qd=s.qd, gripper_opening=s.gripper_opening,
                                 gripper_command=s.gripper_command, grasp_point=s.grasp_point)

    # ---- the RobotInterface: each call must return within the 1 ms cycle
    def time(self) -> float:
        return self.inner.time()

    def period(self) -> float:
        return self.inner.period()

    def state(self, arm: str) -> dlomimic.ArmState:
        return self.delayed[arm]

    def testbed_pose_estimate(self):
        return self.inner.testbed_pose_estimate()

    def command_pose(self, arm: str, pose) -> None:
        self.inner.command_pose(arm, pose)  # raises on a bad pose: run_plan stops the robot

    def command_gripper(self, arm: str, force: float) -> None:
        self.inner.command_gripper(arm, force)

    def step(self):
        sensed = {arm: self.read(arm) for arm in ARMS}  # sensed now, delivered after this step
        try:
            self.inner.step()
        except dlomimic.SafetyError:
            return dlomimic.core.Status.SafetyStop  # fault() says why
        finally:
            self.delayed = sensed
        return None

    def fault(self) -> str:
        return self.inner.fault()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--quick", action="store_true", help="a short grasp-and-lift plan")
    parser.add_argument("--demo", type=Path, help="demonstration to execute (default: record one)")
    parser.add_argument("--axis", choices=AXIS_ESTIMATORS, default=AXIS_ESTIMATORS[0], help="VisionLocator's axis estimator")
    parser.add_argument("--frames", type=int, default=8, help="depth frames averaged per look (default 8)")
    parser.add_argument("--camera-seed", type=int, default=0, help="seed of the camera's depth noise")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    if args.quick:
        scene, demo = sim.SceneParams(), None
    else:
        if args.demo is None:
            from dlomimic.simulation.operator import record_demonstration

            args.demo = args.out / "demo.h5"
            record_demonstration(args.demo, seed=0)
        demo = dlomimic.Demonstration.load(args.demo)
        scene = sim.SceneParams.from_dict(demo.scene)
    simulator = sim.Simulator(scene)
    simulator.reset()
    # The extracted plan carries the whole demonstrated task and its scene; the hand-built
    # grasp-and-lift TaskPlan needs the scene passed along.
    plan = sim.grasp_and_lift_plan(simulator) if demo is None else dlomimic.extract_plan(demo)

    robot = LaggyNoisyRobot(sim.SimRobot(simulator, seed=0), seed=0)
    camera = sim.SimCamera(simulator, depth_noise=0.002, seed=args.camera_seed)
    locator = VisionLocator(camera, simulator.params.markers, tube_radius=simulator.params.tube_radius,
                            frames=args.frames, axis=args.axis,
                            marker_width=simulator.params.marker_width if args.axis == "tube" else None)
    steps = plan.steps if demo is None else plan.segments
    duration = steps[-1].end - steps[0].start
    options = dlomimic.SessionOptions(record=args.out / "drive_a_robot.h5", timeout=2.5 * duration + 60.0)
    result = dlomimic.run_plan(plan, robot, locator, options=options, judge=simulator.constraint_status,
                               scene=scene)
    summary = {key: value for key, value in result.to_dict().items() if key not in ("grasps", "constraint_events")}
    summary["wall_us_per_cycle"] = 1e6 * result.wall_time_s / max(result.time_s / robot.period(), 1.0)
    (args.out / "drive_a_robot.json").write_text(json.dumps(summary, indent=2))
    print(f"reason: {result.reason.name} ({result.message})")
    print(f"constraint_1: {result.constraint_1}")
    print(f"constraint_2: {result.constraint_2}")
    print(f"time_s: {result.time_s:.1f} robot, {result.wall_time_s:.1f} wall "
          f"({summary['wall_us_per_cycle']:.0f} us wall per 1 ms cycle, simulation included)")


if __name__ == "__main__":
    main()
