#include "dlomimic/execution/min_jerk_motion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "dlomimic/math/so3.hpp"
#include "validate.hpp"

namespace dlomimic {

void MinJerkParams::validate(const char* owner) const {
  const std::pair<const char*, double> fields[] = {
      {"speed", speed}, {"angular_speed", angular_speed}, {"min_duration", min_duration}};
  for (const auto& [name, value] : fields) require::positive(std::string(owner) + "." + name, value);
}

Vector7 normalized_pose(const Vector7& pose) {
  Vector7 out = pose;
  const double n = pose.tail<4>().norm();
  if (n > 0.0) out.tail<4>() /= n;
  return out;
}

double MinJerkMotion::profile(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

Status MinJerkMotion::plan(const Vector7& start, const Vector7& goal, const MinJerkParams& params) {
  if (!start.allFinite() || !goal.allFinite() || start.tail<4>().norm() < 0.5 ||
      goal.tail<4>().norm() < 0.5) {
    start_ = goal_ = start.allFinite() ? normalized_pose(start) : goal_;
    duration_ = 0.0;
    return Status::InvalidInput;
  }
  start_ = normalized_pose(start);
  goal_ = normalized_pose(goal);
  const double distance = (goal_.head<3>() - start_.head<3>()).norm();
  const Quaternion q0(start_[3], start_[4], start_[5], start_[6]);
  const Quaternion q1(goal_[3], goal_[4], goal_[5], goal_[6]);
  const double angle = orientation_error(q1, q0).norm();
  duration_ = std::max({params.min_duration, distance / params.speed, angle / params.angular_speed});
  return Status::Ok;
}

Vector7 MinJerkMotion::sample(double t) const {
  if (!(duration_ > 0.0)) return goal_;
  const double s = profile(t / duration_);
  Vector7 out;
  out.head<3>() = start_.head<3>() + s * (goal_.head<3>() - start_.head<3>());
  const Quaternion q = slerp(Quaternion(start_[3], start_[4], start_[5], start_[6]),
                             Quaternion(goal_[3], goal_[4], goal_[5], goal_[6]), s);
  out[3] = q.w(); out[4] = q.x(); out[5] = q.y(); out[6] = q.z();
  return out;
}

}  // namespace dlomimic
