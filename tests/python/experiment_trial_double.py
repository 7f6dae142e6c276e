"""A cheap, deterministic trial function with `execute`'s contract, for testing the experiment
framework (executors, cache, statistics, tables, figures) without minutes of physics per trial.

It is a real computation on the real control core: the end-effector follows a 4 cm downward
reference with a HapticPrimitive (the spec's admittance and time-warp parameters) and meets a
stiff floor whose height is shifted by the seeded base perturbation (magnitude `base_error`,
default the paper's 0.01 m, random direction: dz = dy of the platform). The replay baseline
follows the reference open loop. Outcome: constraint 1 = the peak contact force stayed below
25 N, constraint 2 = the primitive finished within 1.1 times the reference's duration.
"""
from __future__ import annotations

import math
import time

import numpy as np

import dlomimic
from dlomimic.experiments.trials import admittance_params, time_warp

DT = 0.001  # [s]
SAMPLES = 1000  # reference length [samples]
FLOOR_STIFFNESS = 2000.0  # [N/m]
FORCE_LIMIT = 25.0  # [N]


def perturbation(spec) -> dict:
    rng = np.random.default_rng(spec.seed)
    magnitude = 0.01 if spec.base_error is None else spec.base_error
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return {"dx": magnitude * math.cos(angle), "dy": magnitude * math.sin(angle),
            "dyaw": float(rng.uniform(-0.01, 0.01)), "tracking_noise": float(rng.normal(0.0, 0.1))}


def wall_insertion_trial(spec) -> dict:
    offset = perturbation(spec)
    poses = np.tile([0.5, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0], (SAMPLES, 1))
    poses[:, 2] -= np.linspace(0.0, 0.04, SAMPLES)
    wrenches = np.zeros((SAMPLES, 6))
    wrenches[:, 2] = np.linspace(0.0, 2.0, SAMPLES)  # the demonstration pressed down, 2 N at the end
    floor = 0.3 - 0.012 + offset["dy"]  # [m]
    reference = dlomimic.Trajectory(poses, wrenches, DT)

    def contact(z: float) -> float:
        return FLOOR_STIFFNESS * max(0.0, floor - z) + offset["tracking_noise"]

    peak, steps = 0.0, 0
    limit = int(1.1 * SAMPLES)
    if spec.condition == "replay":
        for pose in poses:
            peak = max(peak, contact(pose[2]))
        steps, finished = SAMPLES, True
    else:
        params = admittance_params(spec) or dlomimic.AdmittanceParams.paper(spec.condition)
        primitive = dlomimic.HapticPrimitive(reference, params, time_warp(spec) or dlomimic.TimeWarp())
        primitive.reset(poses[0])
        z = poses[0, 2]
        while not primitive.finished and steps < limit:
            force = contact(z)
            peak = max(peak, force)
            z = primitive.step(np.array([0.0, 0.0, force, 0.0, 0.0, 0.0]), DT)[2]
            steps += 1
        finished = primitive.finished
    constraint_1 = peak < FORCE_LIMIT
    constraint_2 = bool(finished)
    return {"constraint_1": constraint_1, "constraint_2": constraint_2,
            "success": constraint_1 and constraint_2, "time_s": steps * DT, "perturbation": offset,
            "peak_force_n": peak, "status": "finished" if finished else "timeout",
            "seed": spec.seed, "condition": spec.condition}


def slow_trial(spec) -> dict:
    """The same outcome after a fixed sleep: long enough to kill a run between two trials."""
    time.sleep(0.3)
    return wall_insertion_trial(spec)


def stalling_trial(spec) -> dict:
    """The same outcome, at once for seeds 0 and 1 and after 60 s from seed 2 on: a run to
    interrupt while trials are running."""
    if spec.seed >= 2:
        time.sleep(60.0)
    return wall_insertion_trial(spec)
