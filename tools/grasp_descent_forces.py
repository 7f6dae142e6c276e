#!/usr/bin/env python3
"""The force at which a force-limited grasp descent stops (GraspMotionParams.contact_force), and
whether an admittance descent would stop lower (issue 15 item 2, docs/execution.md):

    .venv/bin/python tools/grasp_descent_forces.py [--contact-force 15] [--no-sim]

1. A kinematic hand (it is where it was commanded one cycle before) descends onto a stiff floor
   (1e5 N/m) with the Grasp's minimum-jerk descent (8 cm at 0.12 m/s mean), the floor at several
   heights above the grasp pose, i.e. touched at several speeds:
   - position: the runner's descent, ended in the first cycle whose measured |f| exceeds the
     contact force (GraspMotion);
   - admittance: the descent as the reference of the library's admittance with fixed parameters
     (Table I's zero condition m, d, k, the tracking form), the reference frozen in the first
     cycle past the contact force; and the same with a light 1 kg mass.
2. The simulator (SimRobot, the 80 N safety stop): sim.grasp_and_lift_plan with the grasp target
   3 cm below the true grasp pose (an error of the vision: the fingertips meet the table), at the
   Grasp's speed and slower, contact force off and on. Prints the Grasp's peak |f|, the |f| of
   the cycles before it and how the run ended. About two minutes.
"""
from __future__ import annotations

import argparse

import numpy as np

import dlomimic

DT = 0.001  # [s]
FLOOR_STIFFNESS = 1e5  # [N/m]
APPROACH = 0.08  # [m]: GraspMotionParams.approach, the descent's length
SPEED = 0.12  # [m/s]: GraspMotionParams.motion.speed


def min_jerk(t: float, duration: float) -> float:
    u = min(max(t / duration, 0.0), 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def descent(height: float, contact_force: float, mass: float | None) -> tuple[float, float]:
    """(peak |f| [N], speed at the first contact [m/s]) of a descent from APPROACH above the grasp
    pose (z = 0) onto a floor `height` above it; mass None: position control, else an admittance
    of that mass with Table I's zero d and k."""
    duration = max(0.4, APPROACH / SPEED)  # MinJerkParams {0.12 m/s, 0.6 rad/s, 0.4 s}
    zero = dlomimic.AdmittanceParams.paper("zero")
    admittance = None
    if mass is not None:
        admittance = dlomimic.VariableAdmittance(
            dlomimic.AdmittanceParams(m=mass, d=zero.d, k=zero.k, p_m=0.0, p_d=0.0, p_k=0.0, form="tracking"))
        admittance.reset(np.r_[0.0, 0.0, APPROACH, 1.0, 0.0, 0.0, 0.0])
    measured = APPROACH  # z of the hand [m]
    frozen = None  # the reference once the contact force was exceeded
    peak, contact_speed, previous = 0.0, None, APPROACH
    for n in range(int(3.0 / DT)):
        force = FLOOR_STIFFNESS * max(0.0, height - measured)
        peak = max(peak, force)
        if force > 0.0 and contact_speed is None:
            contact_speed = (previous - measured) / DT
        if force > contact_force and frozen is None:
            frozen = measured  # GraspMotion: close where the hand is
        reference = frozen if frozen is not None else APPROACH * (1.0 - min_jerk(n * DT, duration))
        previous = measured
        if admittance is None:
            measured = reference
        else:
            wrench = np.r_[0.0, 0.0, force, 0.0, 0.0, 0.0]  # the floor pushes up
            command = admittance.step(np.r_[0.0, 0.0, reference, 1.0, 0.0, 0.0, 0.0], np.zeros(6), wrench, DT)
            measured = float(command[2])
    return peak, contact_speed or 0.0


def fake_floor(contact_force: float) -> None:
    print(f"1. kinematic hand onto a {FLOOR_STIFFNESS:g} N/m floor, contact force {contact_force:g} N: peak |f| [N]")
    print("   floor above the grasp pose | speed at contact | position | admittance 8 kg | admittance 1 kg")
    for height in (0.005, 0.01, 0.02, 0.04):
        position, speed = descent(height, contact_force, None)
        heavy, _ = descent(height, contact_force, 8.0)
        light, _ = descent(height, contact_force, 1.0)
        print(f"   {height * 100:4.1f} cm | {speed:5.3f} m/s | {position:6.1f} | {heavy:6.1f} | {light:6.1f}")


class LoweredLocator:
    """OracleLocator's grasp pose moved `depth` [m] further along the approach axis."""

    def __init__(self, simulator, depth: float):
        from dlomimic.perception import OracleLocator

        self.oracle, self.depth = OracleLocator(simulator), depth

    def locate(self, arm, grasp_spec):
        pose = np.array(self.oracle.locate(arm, grasp_spec), float)
        w, x, y, z = pose[3:]
        approach = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])  # tool z
        pose[:3] += self.depth * approach
        return pose


def simulated(contact_force: float) -> None:
    import os
    import tempfile

    import h5py

    from dlomimic.simulation import simulator as sim

    print(f"2. simulator, the grasp target 3 cm too low (the table under the fingers): the Grasp's peak |f|, "
          f"|f| in the cycles before the stop, how it ended")
    print("   descent speed | contact force | peak |f| | |f| 2 and 1 cycles before | gripper then | end")
    with tempfile.TemporaryDirectory() as folder:
        for speed, force in ((0.12, 0.0), (0.12, contact_force), (0.06, contact_force), (0.03, contact_force)):
            simulator = sim.Simulator()
            simulator.reset()
            plan = sim.grasp_and_lift_plan(simulator)
            params = dlomimic.core.TaskRunnerParams()
            params.grasp.contact_force = force
            params.grasp.motion.speed = speed
            path = os.path.join(folder, f"{speed}_{force}.h5")
            result = dlomimic.run_plan(plan, sim.SimRobot(simulator), LoweredLocator(simulator, 0.03), params=params,
                                       options=dlomimic.SessionOptions(record=path), scene=simulator.params)
            with h5py.File(path, "r") as f:
                magnitude = np.linalg.norm(f["left/wrench"][:, :3], axis=1)
                grip = f["left/gripper_command"][:]
            last = int(np.argmax(magnitude))
            print(f"   {speed:.3f} m/s | {force:4.0f} N | {magnitude[last]:6.1f} N | {magnitude[last - 2]:5.1f}, "
                  f"{magnitude[last - 1]:5.1f} N | {'closing' if grip[last] > 0 else 'open'} | {result.reason.name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--contact-force", type=float, default=15.0, help="[N] (default 15)")
    parser.add_argument("--no-sim", action="store_true", help="only the kinematic floor")
    args = parser.parse_args()
    fake_floor(args.contact_force)
    if not args.no_sim:
        simulated(args.contact_force)


if __name__ == "__main__":
    main()
