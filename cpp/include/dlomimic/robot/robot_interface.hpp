#pragma once
// The one interface between controllers/primitives and a robot (simulated or real): state in,
// commands out, one call per control period (1 kHz). Primitives only ever see this, so a hardware
// backend implements it without touching them. Everything here is per-cycle: no allocation, no
// throwing; problems are reported through Status and fault().
#include <array>
#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

//! The two arms of the bimanual robot.
enum class Arm { Left = 0, Right = 1 };

inline constexpr std::array<Arm, 2> kArms = {Arm::Left, Arm::Right};

//! "left" / "right".
const char* to_string(Arm arm);

//! Parses "left" / "right"; anything else throws ParameterError listing the valid names.
Arm arm_from_name(const std::string& name);

using Vector7d = Eigen::Matrix<double, 7, 1>;

//! What the robot senses of one arm at the current control cycle. A robot that cannot measure a
//! field reports NaN where allowed: grasp_point (no contact sensing: the Grasp and Support checks
//! use the gripper opening, GripCheck), q and qd (only recorded). pose, wrench, gripper_opening and
//! gripper_command must be finite: a non-finite one stops the TaskRunner (robot_fault).
struct ArmState {
  Vector7 pose = Vector7::Zero();      //!< end-effector pose [x y z qw qx qy qz], base frame [m]
  Vector6 wrench = Vector6::Zero();    //!< external wrench ON the end-effector, base frame, the
                                       //!< gripper's own weight compensated [N, Nm]
  Vector7d q = Vector7d::Zero();       //!< joint positions [rad] (NaN: not measured)
  Vector7d qd = Vector7d::Zero();      //!< joint velocities [rad/s] (NaN: not measured)
  double gripper_opening = 0.0;        //!< distance between the fingers [m]
  double gripper_command = 0.0;        //!< last gripper command: 0 = open, > 0 = close with [N]
  double grasp_point = 0.0;            //!< arc length of the tube held by the fingers [m];
                                       //!< 0 = not holding (derived from contacts);
                                       //!< NaN = not measured
};

//! A robot driven at a fixed control period.
class RobotInterface {
 public:
  virtual ~RobotInterface() = default;

  //! Time since the start of the session [s].
  virtual double time() const = 0;
  //! Control period [s] (0.001 for the paper's 1 kHz).
  virtual double period() const = 0;
  //! The sensed state of an arm at the current cycle.
  virtual const ArmState& state(Arm arm) const = 0;
  //! The robot's (possibly noisy) estimate of the testbed pose in its base frame.
  virtual Vector7 testbed_pose_estimate() const = 0;

  //! Commands the end-effector pose (base frame) for the next cycle. A non-finite or non-unit
  //! pose is rejected: InvalidInput, the previous command is kept.
  virtual Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) = 0;
  //! Commands the gripper: 0 opens it, a positive value closes it with that force [N].
  virtual Status command_gripper(Arm arm, double force) = 0;

  //! Advances one control period: applies the commands, runs the inner loops, senses. Returns Ok,
  //! SafetyStop (an arm was stopped; see fault()) or PhysicsError.
  virtual Status step() = 0;
  //! Why the last step did not return Ok ("" if it did).
  virtual const std::string& fault() const = 0;
};

}  // namespace dlomimic
