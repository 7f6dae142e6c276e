#!/usr/bin/env python3
"""The README's robot script (the whole plan, run_plan on a Python robot with one cycle of latency,
F/T noise and no grasp point: tests/python/test_robot_script.py's LaggyNoisyRobot) with one-frame
vision at 2 mm of depth noise, for each tube-axis estimate, on camera seeds 0-2; the base stands
where the demonstration's stood. One JSON line per run on stdout:

    .venv/bin/python tools/robot_script_camera.py marker,tube [results/demo.h5] > runs.jsonl

(docs/results/camera/robot_script_2mm.json holds those lines as one JSON list.)
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))

import dlomimic  # noqa: E402
from dlomimic.simulation import simulator as sim  # noqa: E402
from dlomimic.perception import VisionLocator  # noqa: E402
from test_robot_script import LaggyNoisyRobot  # noqa: E402

DEPTH_NOISE = 0.002  # [m]
CAMERA_SEEDS = (0, 1, 2)


def main() -> int:
    demo = dlomimic.Demonstration.load(sys.argv[2] if len(sys.argv) > 2 else "results/demo.h5")
    plan = dlomimic.extract_plan(demo)
    for axis in sys.argv[1].split(","):
        for seed in CAMERA_SEEDS:
            simulator = sim.Simulator(sim.SceneParams.from_dict(demo.scene))
            simulator.reset()
            robot = LaggyNoisyRobot(sim.SimRobot(simulator, seed=0))
            camera = sim.SimCamera(simulator, depth_noise=DEPTH_NOISE, seed=seed)
            extra = {"marker_width": plan.scene["marker_width"]} if axis == "tube" else {}
            locator = VisionLocator(camera, plan.scene["markers"], tube_radius=plan.scene["tube_radius"], axis=axis,
                                    **extra)
            result = dlomimic.run_plan(plan, robot, locator)
            print(json.dumps({"axis": axis, "camera_seed": seed, "reason": result.reason.name,
                              "constraints": [bool(c) for c in simulator.constraint_status()],
                              "time_s": result.time_s}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
