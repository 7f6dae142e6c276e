#pragma once
// The simulated robot: dlomimic::RobotInterface over the MuJoCo Simulator, one CartesianController
// per arm and the safety layer. One step() is one 1 kHz control cycle:
//   1. per arm (unless safety-stopped): rate-limited Cartesian command -> differential IK ->
//      joint servo targets (cartesian_controller.hpp);
//   2. one physics step (Simulator::step: arm gravity compensation, joint servos, contacts; it
//      leaves the new state's kinematics and contacts current);
//   3. sense: pose, wrench, joints, gripper, grasp point;
//   4. safety: an arm whose sensed contact force |f| exceeds SafetyLimits::contact_force (or is not
//      finite) is stopped: it holds its current joint positions and ignores pose commands until
//      clear_safety_stop(); while any arm is stopped, step() returns Status::SafetyStop and fault()
//      names the arm, the force and the time. The physics keeps running (the other arm still moves).
// Non-owning: the Simulator must outlive the SimRobot. After Simulator::reset()/restore(), call
// SimRobot::reset(). Allocation-free per cycle.
#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "dlomimic/robot/robot_interface.hpp"
#include "dlomimic/robot/safety.hpp"
#include "dlomimic/sim/cartesian_controller.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace dlomimic::sim {

//! Parameters of the simulated robot.
struct SimRobotParams {
  CartesianControllerParams control;  //!< differential IK and tracking, both arms
  SafetyLimits limits;                //!< safety limits, both arms
  //! Magnitude bound of the tracking-system error on the testbed position estimate [m]: the
  //! estimate is the true pose plus an offset drawn uniformly from the ball of this radius, once
  //! per session (reset). Paper Sec. IV-B: "the tracking system has a variance of +-0.005 m".
  double testbed_noise = 0.005;
  std::uint64_t seed = 0;  //!< seed of the testbed estimate noise [-]
};

//! Throws ParameterError naming the field and value for an out-of-range parameter.
void validate(const SimRobotParams& params);

class SimRobot : public RobotInterface {
 public:
  //! Drives `simulator` (which must have both arms). Throws ParameterError for bad parameters or a
  //! model without the arms. Calls reset().
  explicit SimRobot(Simulator& simulator, const SimRobotParams& params = SimRobotParams());

  double time() const override { return sim_.time(); }
  double period() const override { return sim_.timestep(); }
  const ArmState& state(Arm arm) const override { return state_[index(arm)]; }
  Vector7 testbed_pose_estimate() const override;
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override;
  Status command_gripper(Arm arm, double force) override;
  Status step() override;
  const std::string& fault() const override { return fault_; }

  //! Runs n control cycles holding the last commands; stops at the first cycle that is not Ok and
  //! returns its status. Never allocates.
  Status run(int n);
  //! Re-initialises from the simulator's current state: commands = measured poses, no safety stop,
  //! a new testbed estimate sample (seeded: the k-th reset after construction draws the k-th
  //! sample), sensed state refreshed.
  void reset();
  //! True while the arm is held by a safety stop.
  bool stopped(Arm arm) const { return stopped_[index(arm)]; }
  //! Releases a safety-stopped arm: its command becomes its current pose. fault() is cleared once
  //! no arm is stopped. The arm is usually still pressing when released, so until its force has
  //! dropped below the limit once it stops again only if the force grows beyond the force at
  //! release: the arm can be moved out of the contact.
  void clear_safety_stop(Arm arm);

  //! Where the cycles' wall time went since construction or clear_profile() (steady clock).
  struct Profile {
    std::int64_t cycles = 0;  //!< control cycles [-]
    double control_s = 0.0;   //!< Cartesian controllers: rate limits, FK, IK [s]
    double physics_s = 0.0;   //!< Simulator::step [s]
    double sense_s = 0.0;     //!< sensing and the safety check [s]
  };
  const Profile& profile() const { return profile_; }
  void clear_profile() { profile_ = Profile(); }

  const CartesianController& controller(Arm arm) const { return controllers_[index(arm)]; }
  const SimRobotParams& params() const { return params_; }
  Simulator& simulator() { return sim_; }

 private:
  static int index(Arm arm) { return static_cast<int>(arm); }
  void refresh_kinematics();
  void sense();
  void sample_testbed_noise();

  Simulator& sim_;
  SimRobotParams params_;
  std::array<CartesianController, 2> controllers_;
  std::array<ArmState, 2> state_;
  std::array<bool, 2> stopped_{};
  std::array<double, 2> force_allowance_{};  // current stop threshold per arm [N]
  std::string fault_;
  std::mt19937_64 rng_;
  Vector3 testbed_offset_ = Vector3::Zero();  // tracking error of the estimate, base frame [m]
  Profile profile_;
};

}  // namespace dlomimic::sim
