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
    magnitude = spec.perturbation_model().base_error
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
    reference = dlomimic.core.Trajectory(poses, wrenches, DT)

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


# --- stand-ins with a known tolerance (tests/python/test_tolerance.py) ----------------------------

#: Grid step of the stand-ins' tolerances [m] (the tolerance study's default grid).
TOLERANCE_STEP = 0.005
_CONDITION_OFFSET = {"zero": 0, "normal": 0, "high": 3, "replay": -4}
_DIRECTION_OFFSET = {"x+": 2, "x-": -3}


def known_tolerance_index(condition: str, seed: int, direction: str) -> int:
    """The stand-in's tolerance as a grid index k in -1..17: it inserts at base errors
    r <= k * TOLERANCE_STEP and at none above (-1: not even at 0; 17: beyond the default grid)."""
    return (5 * seed + _CONDITION_OFFSET[condition] + _DIRECTION_OFFSET.get(direction, 0)) % 19 - 1


def threshold_outcome(spec, inserts: bool) -> dict:
    """A trial line's result with `execute`'s fields: success or, for a failure, a location that
    depends on how far beyond the tolerance the error is (a safety stop in the left re-grasp, a lost
    support, or the plan done without constraint 2)."""
    error = spec.perturbation_model().base_error
    beyond = error - TOLERANCE_STEP * known_tolerance_index(spec.condition, spec.seed, spec.perturbation_model().direction)
    result = {"constraint_1": True, "constraint_2": True, "success": True, "time_s": 100.0 + 100.0 * error,
              "peak_force_n": 30.0 + 100.0 * error, "reason": "done", "status": "done", "seed": spec.seed,
              "condition": spec.condition, "safety_stop": None, "stop_step": None, "stop_state": None,
              "constraint_2_time_s": 107.0, "states_reached": 10, "states_total": 10}
    if inserts:
        return result
    if beyond > 0.02 + 1e-9:
        return result | {"constraint_2": False, "success": False, "reason": "safety_stop", "status": "safety_stop",
                         "constraint_2_time_s": None, "states_reached": 6, "stop_step": 5, "stop_state": "G_l S_r",
                         "safety_stop": {"step": 5, "state": "G_l S_r", "arm": "left", "force_n": 95.0, "t_s": 55.0}}
    if beyond > 0.01 + 1e-9:
        return result | {"constraint_2": False, "success": False, "reason": "support_lost", "status": "support_lost",
                         "constraint_2_time_s": None, "states_reached": 8, "stop_step": 7, "stop_state": "S_l G_r"}
    return result | {"constraint_2": False, "success": False, "constraint_2_time_s": None}


def threshold_trial(spec) -> dict:
    """Inserts iff the base error is at most the known tolerance (monotone in the error)."""
    error = spec.perturbation_model().base_error
    k = known_tolerance_index(spec.condition, spec.seed, spec.perturbation_model().direction)
    return threshold_outcome(spec, error <= k * TOLERANCE_STEP + 1e-9)


def island_trial(spec) -> dict:
    """Not monotone: inserts up to the known tolerance and again at exactly 20 mm beyond it."""
    error = spec.perturbation_model().base_error
    k = known_tolerance_index(spec.condition, spec.seed, spec.perturbation_model().direction)
    island = abs(error - (k + 4) * TOLERANCE_STEP) < 1e-9
    return threshold_outcome(spec, error <= k * TOLERANCE_STEP + 1e-9 or island)
