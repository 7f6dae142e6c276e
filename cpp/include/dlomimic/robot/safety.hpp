#pragma once
// The safety layer that every commanded motion passes through (simulation and, later, hardware):
// the commanded end-effector motion is rate-limited to a Cartesian speed, the commanded joint
// motion to per-joint velocities, and a contact force beyond a threshold on the wrist F/T stops the
// arm. Speeds are saturated (the motion gets slower, never refused); the force threshold is a stop:
// the arm holds its current joint positions and the robot reports Status::SafetyStop with a fault
// naming the arm, the force and the time (in Python: dlomimic.SafetyError with that message).
// MuJoCo-free: only Eigen.
#include <cstddef>

#include "dlomimic/math/pose.hpp"

namespace dlomimic {

using Vector7d = Eigen::Matrix<double, 7, 1>;

//! The limits the safety layer enforces on one arm.
struct SafetyLimits {
  //! Cartesian speed limit of the commanded end-effector motion, translation [m/s].
  double linear_speed = 0.3;
  //! Cartesian speed limit of the commanded end-effector motion, rotation [rad/s].
  double angular_speed = 1.0;
  //! Acceleration limit of the commanded motion, translation [m/s^2]. The joint servos are
  //! underdamped (like a real arm's position loop): a velocity STEP makes the arm overshoot the
  //! speed limit by ~13% (at 1.5 m/s^2), 25% (step); at 0.8 m/s^2 the measured overshoot is <4%.
  double linear_acceleration = 0.8;
  //! Acceleration limit of the commanded motion, rotation [rad/s^2].
  double angular_acceleration = 3.0;
  //! Joint velocity limits of the commanded joint motion [rad/s]; the default is the nominal
  //! rating of a KUKA LWR 4 (110, 110, 128, 128, 204, 184, 184 deg/s).
  Vector7d joint_velocity =
      (Vector7d() << 1.9199, 1.9199, 2.2340, 2.2340, 3.5605, 3.2114, 3.2114).finished();
  //! Contact-force threshold: the arm stops when the norm of the sensed (gravity-compensated)
  //! F/T force exceeds it [N].
  double contact_force = 80.0;
};

//! Throws ParameterError naming the field and the value if a limit is not finite and positive.
void validate(const SafetyLimits& limits);

//! State of the commanded-motion limiter: the limited pose and its velocity (base frame).
struct LimitedMotion {
  Pose pose;                                  //!< limited pose [m], unit quaternion
  Vector3 linear_velocity = Vector3::Zero();  //!< [m/s]
  Vector3 angular_velocity = Vector3::Zero(); //!< [rad/s], base frame
};

//! Moves the limited pose towards `target` along the shortest path (straight line in position,
//! shortest arc in orientation, independently) with at most the speed and acceleration limits,
//! braking (v = sqrt(2 a d)) so as to stop on the target; snaps onto it once one step reaches it.
//! In place. Returns the displacement of this cycle [dp (m); rotation vector (rad)], so that the
//! new orientation is exp(rotation) * old. Allocation-free.
Vector6 limit_motion(LimitedMotion& motion, const Pose& target, const SafetyLimits& limits,
                     double dt);

//! Scales a Cartesian displacement [dp; dr] uniformly so that |dp| <= max_linear and
//! |dr| <= max_angular (direction kept). Returns the scale applied (1 = unchanged).
double saturate_twist(Eigen::Ref<Vector6> displacement, double max_linear, double max_angular);

//! Scales a joint displacement uniformly so that |dq_i| <= max_step_i for every joint (direction
//! kept). Returns the scale applied (1 = unchanged).
double saturate_joint_step(Eigen::Ref<Vector7d> dq, const Eigen::Ref<const Vector7d>& max_step);

//! Writes the safety-stop fault message into `buffer` (NUL-terminated, truncated to `size`):
//! "safety stop: left arm contact force 123.4 N exceeds the limit 80.0 N at t = 1.234 s".
//! Allocation-free; returns the number of characters written (without the NUL).
int format_force_fault(char* buffer, std::size_t size, const char* arm, double force, double limit,
                       double time);

}  // namespace dlomimic
