#!/usr/bin/env python3
"""How far off the tube axis at the first look of a demonstration's execution comes out, against
the simulator's true centreline, with the experiments' depth noise (Gaussian, 2 mm by default):

    .venv/bin/python tools/look_axis_error.py [--demo results/demo.h5] [--seeds 8] [--frames 8]

The robot (SimRobot on the demonstration's base) runs the plan to its first Grasp; at that look it
prints, per camera seed, the angle [deg] between the true axis and the axis `VisionLocator` fits:
the marker alone (axis="marker", the default) from one frame and from the mean depth of `--frames`
frames (`frames=`, as examples/02_drive_a_robot.py looks), and the axis refined by the bare tube
next to the marker (axis="tube") from one frame. Used for the figures in docs/robots.md; about a
minute.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import dlomimic
from dlomimic.simulation import simulator as sim
from dlomimic.perception import OracleLocator, VisionLocator


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--demo", type=Path, default=Path("results/demo.h5"))
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--depth-noise", type=float, default=0.002, help="[m]")
    args = parser.parse_args()

    demo = dlomimic.Demonstration.load(args.demo)
    scene = sim.SceneParams.from_dict(demo.scene)
    simulator = sim.Simulator(scene)
    simulator.reset()
    params = dlomimic.core.TaskRunnerParams()
    params.base_pose = simulator.base_pose()
    runner = dlomimic.core.TaskRunner(sim.SimRobot(simulator, seed=0),
                                 dlomimic.execution.to_task_plan(dlomimic.extract_plan(demo)), params)
    while runner.run(2000) is not dlomimic.RunReason.need_grasp_target:
        runner.clear_block()
    arm, spec = runner.pending_grasp_arm, runner.pending_grasp
    oracle = OracleLocator(simulator)
    oracle.locate(arm, spec)
    truth = oracle.last_axis
    markers = simulator.params.markers

    def axis_of(camera, **options) -> np.ndarray:
        locator = VisionLocator(camera, markers, tube_radius=scene.tube_radius, **options)
        locator.locate(arm, spec)
        return locator.last_axis

    def degrees(axis) -> float:
        return math.degrees(math.acos(min(1.0, abs(float(np.dot(axis, truth))))))

    noisy = lambda seed: sim.SimCamera(simulator, depth_noise=args.depth_noise, seed=seed)  # noqa: E731
    print(f"first look: {arm} arm, arc length {spec.arc_length:.3f} m, t = {simulator.time:.3f} s; "
          f"noise-free {degrees(axis_of(sim.SimCamera(simulator))):.2f} deg")
    for label, options in ((f"one frame, depth noise {1e3 * args.depth_noise:g} mm", {}),
                           (f"mean of {args.frames} frames", {"frames": args.frames}),
                           ("one frame, refined by the tube", {"axis": "tube"})):
        errors = [degrees(axis_of(noisy(seed), **options)) for seed in range(args.seeds)]
        print(f"{label}: {' '.join(f'{e:.2f}' for e in errors)} deg (mean {np.mean(errors):.2f})")


if __name__ == "__main__":
    main()
