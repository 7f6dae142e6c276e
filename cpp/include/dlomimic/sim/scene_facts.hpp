#pragma once
// The facts of a BUILT scene, read back from the compiled MuJoCo model (not from the parameters
// it was generated from), for `dlomimic scene --json`, reports and tests.
#include <array>
#include <string>
#include <vector>

#include "dlomimic/math/pose.hpp"
#include "dlomimic/sim/scene.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace dlomimic::sim {

//! One wall-pair constraint as built.
struct ConstraintFacts {
  std::string name;            //!< "c1", "c2", ...
  double wall_length = 0.0;    //!< along the tube direction [m]
  double wall_height = 0.0;    //!< above the table top [m]
  double wall_gap = 0.0;       //!< clear distance between the walls [m]
  Vector7 pose_world = Vector7::Zero();  //!< constraint frame (gap centre on the table) in the world
  Vector7 pose_base = Vector7::Zero();   //!< the same in the robot base frame
};

struct SceneFacts {
  double timestep = 0.0;                //!< [s]
  double tube_length = 0.0;             //!< segments x segment length [m]
  double tube_radius = 0.0;             //!< capsule radius [m]
  double tube_mass = 0.0;               //!< sum of the segment masses [kg]
  int tube_segments = 0;                //!< [-]
  double tube_bending_stiffness = 0.0;  //!< EI = joint stiffness x segment length [N m^2]
  double tube_joint_damping = 0.0;      //!< [N m s/rad]
  std::vector<ConstraintFacts> constraints;
  std::array<int, 2> arm_dof{};         //!< joints named <arm>/joint* (left, right) [-]
  CameraIntrinsics camera;              //!< the head camera at the offscreen buffer size
  std::vector<double> marker_arc_lengths;  //!< centre of each marker ring [m]
};

//! Reads the facts from the simulator's model (and its current base pose for pose_base).
SceneFacts scene_facts(const Simulator& sim);

}  // namespace dlomimic::sim
