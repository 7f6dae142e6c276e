#pragma once
// Timing of the simulated robot's 1 kHz control cycle against the bare physics, measured in C++
// loops (`dlomimic bench sim`). Figures only; nothing here is asserted by tests.
#include "dlomimic/sim/simulator.hpp"

namespace dlomimic::sim {

//! Wall-clock costs per call [us] (medians over blocks).
struct SimTiming {
  double bare_step_us = 0.0;     //!< mj_step on a copy of the scene's data (servos at rest) [us]
  double control_cycle_us = 0.0; //!< SimRobot::step, both arms moving: IK x2, servo, physics
                                 //!< step with gravity compensation, kinematics refresh, sensing,
                                 //!< safety check [us]
  double ik_us = 0.0;            //!< CartesianController::update of one arm [us]
  double refresh_sense_us = 0.0; //!< mj_kinematics + mj_comPos + sensing both arms [us]
  int contacts = 0;              //!< contacts in the scene at the end of the controlled run [-]
  int steps = 0;                 //!< control cycles measured (as many bare steps) [-]
};

//! Runs `steps` bare mj_step calls and `steps` SimRobot cycles (both arms commanded 5 cm away),
//! interleaved in blocks of 100 so that machine load hits both alike, from the simulator's
//! current state; restores that state afterwards. Throws ParameterError for steps < 100.
SimTiming time_sim_robot(Simulator& simulator, int steps);

}  // namespace dlomimic::sim
