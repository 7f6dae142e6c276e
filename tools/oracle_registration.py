#!/usr/bin/env python3
"""A hypothesis check for the robustness study (issue 15), not a feature: does an execution at a
base error insert once its haptic references are registered to the testbed's TRUE offset?

    .venv/bin/python tools/oracle_registration.py DEMO.h5 CONDITION SEED BASE_ERROR DIRECTION [--record OUT.h5]

The plan's Manipulate references P_i are shifted by the true base offset of the study's trial
(`TrialSpec` with `PerturbationModel(base_error, direction)`: the same perturbation, noise and options): seen from
the perturbed base the testbed sits at -(dx, dy) rotated by -dyaw, so every reference position gets
that shift (orientations and wrenches unchanged; Grasp, Support and Idle as in the study). The
execution is otherwise the study's. Prints one JSON line. If an oracle-registered reference does
not insert where the unregistered one fails, the reference offset is not what fails, and a
registration from the vision's grasp offsets cannot help either.
"""
from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

import dlomimic
from dlomimic.execution import simulated as execution
from dlomimic.core import Trajectory
from dlomimic.experiments.trials import TrialOptions, TrialSpec
from dlomimic.plan import Plan, extract_plan


def registered(plan: Plan, shift: np.ndarray) -> Plan:
    """`plan` with every Manipulate reference position moved by `shift` [m] (base frame)."""
    def step(s):
        if s.reference is None:
            return s
        poses = np.array(s.reference.poses)
        poses[:, :3] += shift
        return dataclasses.replace(s, reference=Trajectory(poses, np.array(s.reference.wrenches), s.reference.dt))
    return dataclasses.replace(plan, left=[step(s) for s in plan.left], right=[step(s) for s in plan.right])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("demo")
    parser.add_argument("condition")
    parser.add_argument("seed", type=int)
    parser.add_argument("base_error", type=float, help="[m]")
    parser.add_argument("direction", help="x+, x-, x, y, radial or box (execute's --error-direction)")
    parser.add_argument("--record", help="record the execution to this HDF5 file (replaced if it exists)")
    args = parser.parse_args()
    perturbation = dlomimic.PerturbationModel(base_error=args.base_error, direction=args.direction)
    spec = TrialSpec(demo=args.demo, condition=args.condition, seed=args.seed,
                     options=TrialOptions(perturbation=perturbation))
    demo = dlomimic.Demonstration.load(args.demo)
    drawn = spec.perturbation_model().draw(args.seed)
    c, s = np.cos(-drawn.dyaw), np.sin(-drawn.dyaw)
    shift = -np.array([c * drawn.dx - s * drawn.dy, s * drawn.dx + c * drawn.dy, 0.0])
    run = dataclasses.replace(spec.run_options(), record=args.record, overwrite=True)
    result = execution.execute(registered(extract_plan(demo), shift), spec.execution_condition, args.seed,
                               perturbation=spec.perturbation_model(), control=spec.control_options(), run=run,
                               scene=demo.scene).to_dict()
    print(json.dumps({"condition": args.condition, "seed": args.seed, "base_error": args.base_error,
                      "direction": args.direction, "dx": drawn.dx, "dy": drawn.dy, "shift": shift.tolist(),
                      "constraint_1": result["constraint_1"], "constraint_2": result["constraint_2"],
                      "reason": result["reason"], "message": result["message"], "time_s": result["time_s"],
                      "peak_force": result["peak_force"]}))


if __name__ == "__main__":
    main()
