#include "dlomimic/execution/support_primitive.hpp"

#include <cmath>

#include "validate.hpp"

namespace dlomimic {

void SupportParams::validate() const {
  motion.validate("SupportParams.motion");
  require::positive("SupportParams.grip_force", grip_force, " N");
  require::non_negative("SupportParams.loss_time", loss_time, " s");
}

SupportPrimitive::SupportPrimitive(const SupportParams& params, const GripCheck& grip_check)
    : params_(params), grip_check_(grip_check) {
  params_.validate();
  grip_check_.validate("SupportPrimitive.grip_check");
}

Status SupportPrimitive::reset(const ArmState& state) {
  empty_time_ = 0.0;
  lost_ = false;
  two_moves_ = false;
  if (!state.pose.allFinite()) return Status::InvalidInput;
  setpoint_ = state.pose;
  time_ = 0.0;
  motion_.plan(setpoint_, setpoint_, params_.motion);
  time_ = motion_.duration();
  return Status::Ok;
}

Status SupportPrimitive::reset(const ArmState& state, const Vector7& reference,
                               const Vector7& reference_end) {
  const Status status = reset(state);
  if (status != Status::Ok) return status;
  if (!reference.allFinite() || !reference_end.allFinite()) return Status::InvalidInput;
  const Vector7 r0 = normalized_pose(reference), r1 = normalized_pose(reference_end);
  const Quaternion q0(r0[3], r0[4], r0[5], r0[6]), q1(r1[3], r1[4], r1[5], r1[6]);
  const Vector7 start = normalized_pose(state.pose);
  const Quaternion qs(start[3], start[4], start[5], start[6]);
  const Quaternion q = ((q1 * q0.conjugate()) * qs).normalized();
  Vector7 goal;
  goal << start.head<3>() + (r1.head<3>() - r0.head<3>()), q.w(), q.x(), q.y(), q.z();
  two_moves_ = params_.lift_first && (goal.head<2>() - start.head<2>()).norm() > 1e-6 &&
               goal[2] > start[2] + 1e-6;
  if (two_moves_) {
    Vector7 raised = start;
    raised[2] = goal[2];
    motion_.plan(start, raised, params_.motion);
    across_.plan(raised, goal, params_.motion);
  } else {
    motion_.plan(start, goal, params_.motion);
  }
  time_ = 0.0;
  return Status::Ok;
}

Status SupportPrimitive::step(const ArmState& state, double dt, ArmCommand& command) {
  if (std::isinf(state.grasp_point) || !std::isfinite(dt)) return Status::InvalidInput;
  time_ += dt;
  setpoint_ = two_moves_ && time_ > motion_.duration() ? across_.sample(time_ - motion_.duration())
                                                       : motion_.sample(time_);
  command.pose = setpoint_;
  command.gripper = params_.grip_force;
  empty_time_ = grip_check_.holds(state) ? 0.0 : empty_time_ + dt;
  if (empty_time_ > params_.loss_time) lost_ = true;
  return Status::Ok;
}

}  // namespace dlomimic
