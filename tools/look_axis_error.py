#!/usr/bin/env python3
"""How far off the tube axis at the first look of a demonstration's execution comes out, against
the simulator's true centreline, with the experiments' depth noise (Gaussian, 2 mm by default):

    .venv/bin/python tools/look_axis_error.py [--demo results/demo.h5] [--seeds 8] [--frames 8]

The robot (SimRobot on the demonstration's base) runs the plan to its first Grasp; at that look it
prints, per camera seed, the angle [deg] between the true axis and the axis `VisionLocator` fits
(the marker alone) from one frame, from the mean depth of `--frames` frames (the camera of
examples/02_drive_a_robot.py), and from one frame with `detect_marker`'s refinement by the bare
tube next to the marker (`tube_radius=`, which VisionLocator does not use). Used for the figures in
docs/robots.md (issue 11's example); about a minute.
"""
from __future__ import annotations

import argparse
import importlib.util
import math
from pathlib import Path

import numpy as np

import dlomimic
from dlomimic import sim
from dlomimic.perception import MARKER_THICKNESS, OracleLocator, VisionLocator, _Frame
from dlomimic.vision import detect_marker

REPO = Path(__file__).resolve().parents[1]


def averaging_camera():
    spec = importlib.util.spec_from_file_location("drive_a_robot", REPO / "examples" / "02_drive_a_robot.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example.AveragingCamera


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
    params = dlomimic.TaskRunnerParams()
    params.base_pose = simulator.base_pose()
    runner = dlomimic.TaskRunner(sim.SimRobot(simulator, seed=0),
                                 dlomimic.to_task_plan(dlomimic.extract_plan(demo), demo), params)
    while runner.run(2000) != "need_grasp_target":
        runner.clear_block()
    arm, spec = runner.pending_grasp_arm, runner.pending_grasp
    oracle = OracleLocator(simulator)
    oracle.locate(arm, spec)
    truth = oracle.last_axis
    markers = simulator.params.markers
    Averaging = averaging_camera()

    def marker_only(camera) -> np.ndarray:
        locator = VisionLocator(camera, markers, tube_radius=scene.tube_radius)
        locator.locate(arm, spec)
        return locator.last_axis

    def refined(camera) -> np.ndarray:
        k = int(np.argmin([abs(m.arc_length - spec.arc_length) for m in markers]))
        rgb, depth = camera.capture()
        pose = np.asarray(camera.pose(), float)
        detection = detect_marker(_Frame(rgb, depth, camera.intrinsics, pose), markers[k].color_a,
                                  markers[k].color_b, scene.tube_radius + MARKER_THICKNESS, camera_pose=pose,
                                  near=np.asarray(spec.setpoint)[:3], tube_radius=scene.tube_radius,
                                  optical_frame=camera.optical_frame)
        return detection.axis

    def degrees(axis) -> float:
        return math.degrees(math.acos(min(1.0, abs(float(np.dot(axis, truth))))))

    noisy = lambda seed: sim.SimCamera(simulator, depth_noise=args.depth_noise, seed=seed)  # noqa: E731
    print(f"first look: {arm} arm, arc length {spec.arc_length:.3f} m, t = {simulator.time:.3f} s; "
          f"noise-free {degrees(marker_only(sim.SimCamera(simulator))):.2f} deg")
    for label, axis_of in ((f"one frame, depth noise {1e3 * args.depth_noise:g} mm", lambda s: marker_only(noisy(s))),
                           (f"mean of {args.frames} frames", lambda s: marker_only(Averaging(noisy(s), args.frames))),
                           ("one frame, refined by the tube", lambda s: refined(noisy(s)))):
        errors = [degrees(axis_of(seed)) for seed in range(args.seeds)]
        print(f"{label}: {' '.join(f'{e:.2f}' for e in errors)} deg (mean {np.mean(errors):.2f})")


if __name__ == "__main__":
    main()
