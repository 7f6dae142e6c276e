#pragma once
// A point-to-point end-effector motion with the minimum-jerk time law (Flash & Hogan 1985):
// s(u) = 10 u^3 - 15 u^4 + 6 u^5, u = t / T in [0, 1]; position interpolates linearly in s,
// orientation by slerp in s (shortest arc). Zero velocity and acceleration at both ends, so the
// position-controlled arm starts and stops without jerk. The duration follows from the distance:
// T = max(min_duration, |dp| / speed, angle / angular_speed).
#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

//! Speed limits that set the duration of a minimum-jerk motion.
struct MinJerkParams {
  double speed = 0.10;          //!< mean translational speed [m/s]
  double angular_speed = 0.5;   //!< mean rotational speed [rad/s]
  double min_duration = 0.3;    //!< shortest motion [s]

  //! Throws ParameterError naming the field and value unless all are finite and > 0.
  void validate(const char* owner) const;
};

class MinJerkMotion {
 public:
  //! A motion from `start` to `goal` (poses [x y z qw qx qy qz], quaternions normalised).
  //! Per-cycle safe: no allocation; a non-finite input gives InvalidInput and a zero-length motion.
  Status plan(const Vector7& start, const Vector7& goal, const MinJerkParams& params);
  //! Pose at time t since the start [s] (clamped to [0, duration]).
  Vector7 sample(double t) const;
  double duration() const { return duration_; }  //!< [s]
  const Vector7& goal() const { return goal_; }
  //! The minimum-jerk profile s(u) for u in [0, 1] (clamped).
  static double profile(double u);

 private:
  Vector7 start_ = Vector7::Zero();
  Vector7 goal_ = Vector7::Zero();
  double duration_ = 0.0;
};

//! Pose with its quaternion normalised (w >= 0 not enforced).
Vector7 normalized_pose(const Vector7& pose);

}  // namespace dlomimic
