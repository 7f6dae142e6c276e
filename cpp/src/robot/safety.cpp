#include "dlomimic/robot/safety.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "dlomimic/error.hpp"
#include "dlomimic/math/so3.hpp"
#include "validate.hpp"

namespace dlomimic {

void validate(const SafetyLimits& limits) {
  require::positive("SafetyLimits.linear_speed [m/s]", limits.linear_speed);
  require::positive("SafetyLimits.angular_speed [rad/s]", limits.angular_speed);
  require::positive("SafetyLimits.linear_acceleration [m/s^2]", limits.linear_acceleration);
  require::positive("SafetyLimits.angular_acceleration [rad/s^2]", limits.angular_acceleration);
  for (int i = 0; i < 7; ++i) {
    require::positive("SafetyLimits.joint_velocity[" + std::to_string(i) + "] [rad/s]",
                       limits.joint_velocity[i]);
  }
  require::positive("SafetyLimits.contact_force [N]", limits.contact_force);
}

namespace {

// One translational or rotational part of the limiter: e is what is left to go, v the velocity.
Vector3 limit_part(const Vector3& e, Vector3& v, double v_max, double a_max, double dt) {
  const double dist = e.norm();
  Vector3 v_des = Vector3::Zero();
  // Braking speed of the discrete profile: from v, decelerating by a dt per step, the distance
  // covered is v^2 / (2a) + v dt / 2; the speed that covers exactly `dist` is its positive root.
  const double brake = a_max * (-0.5 * dt + std::sqrt(0.25 * dt * dt + 2.0 * dist / a_max));
  if (dist > 0.0) v_des = e / dist * std::min(v_max, brake);
  Vector3 dv = v_des - v;
  const double n = dv.norm();
  if (n > a_max * dt) dv *= a_max * dt / n;
  v += dv;
  Vector3 step = v * dt;
  // Arrived within this step at a speed that braking brought down to ~2 a dt: snap onto the target
  // (a faster pass through it, after a target jump, overshoots and comes back instead).
  if (step.norm() >= dist && v.norm() <= 2.0 * a_max * dt * (1.0 + 1e-9)) {
    step = e;
    v.setZero();
  }
  return step;
}

}  // namespace

Vector6 limit_motion(LimitedMotion& motion, const Pose& target, const SafetyLimits& limits,
                     double dt) {
  const Vector3 dp = limit_part(target.position - motion.pose.position, motion.linear_velocity,
                                limits.linear_speed, limits.linear_acceleration, dt);
  // Rotation that takes the limited orientation to the target one, in the base frame.
  const Vector3 dr = limit_part(orientation_error(target.orientation, motion.pose.orientation),
                                motion.angular_velocity, limits.angular_speed,
                                limits.angular_acceleration, dt);
  motion.pose.position += dp;
  motion.pose.orientation = (exp_so3(dr) * motion.pose.orientation).normalized();
  Vector6 step;
  step << dp, dr;
  return step;
}

double saturate_twist(Eigen::Ref<Vector6> displacement, double max_linear, double max_angular) {
  const double lin = displacement.head<3>().norm();
  const double ang = displacement.tail<3>().norm();
  double scale = 1.0;
  if (lin > max_linear) scale = std::min(scale, max_linear / lin);
  if (ang > max_angular) scale = std::min(scale, max_angular / ang);
  displacement *= scale;
  return scale;
}

double saturate_joint_step(Eigen::Ref<Vector7d> dq, const Eigen::Ref<const Vector7d>& max_step) {
  double scale = 1.0;
  for (int i = 0; i < 7; ++i) {
    const double a = std::abs(dq[i]);
    if (a > max_step[i]) scale = std::min(scale, max_step[i] / a);
  }
  dq *= scale;
  return scale;
}

int format_force_fault(char* buffer, std::size_t size, const char* arm, double force, double limit,
                       double time) {
  const int n = std::snprintf(buffer, size,
                              "safety stop: %s arm contact force %.1f N exceeds the limit %.1f N "
                              "at t = %.3f s",
                              arm, force, limit, time);
  return n < 0 ? 0 : std::min<int>(n, static_cast<int>(size) - 1);
}

}  // namespace dlomimic
