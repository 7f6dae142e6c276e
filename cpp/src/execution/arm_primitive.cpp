#include "dlomimic/execution/arm_primitive.hpp"

#include <algorithm>

namespace dlomimic {

Vector7 carry_start(const Vector7& reference, const Vector7& actual, CarryMode mode) {
  Vector7 start = reference;
  if (mode == CarryMode::Absolute) start.head<3>() = actual.head<3>();
  if (mode == CarryMode::Height) start[2] = actual[2];
  return start;
}

Status RunningGrasp::start(const ArmState& state, const GraspSpec& spec, const Vector7& target, CarryMode carry) {
  if (!spec.carry_to) return motion_.reset(state, target, spec.arc_length);
  return motion_.reset(state, target, spec.arc_length, carry_start(spec.grasp_pose, target, carry), *spec.carry_to);
}

PrimitiveStop RunningGrasp::step(const ArmState& state, double dt, ArmCommand& command) {
  motion_.step(state, dt, command);
  return motion_.failed() ? PrimitiveStop::GraspFailed : PrimitiveStop::None;
}

void RunningGrasp::explain(std::string& message) const {
  message.append(" grasp failed: ");
  message.append(motion_.failure());
}

Status RunningSupport::start(const ArmState& state, const SupportSpec& spec, CarryMode carry) {
  if (!spec.motion) return support_.reset(state);
  return support_.reset(state, carry_start(spec.motion->start, state.pose, carry), spec.motion->end);
}

PrimitiveStop RunningSupport::step(const ArmState& state, double dt, ArmCommand& command) {
  support_.step(state, dt, command);
  return support_.lost() ? PrimitiveStop::SupportLost : PrimitiveStop::None;
}

void RunningSupport::explain(std::string& message) const {
  message.append(" arm lost the tube while supporting");
}

Status RunningManipulate::start(const ArmState& state, HapticPrimitive& haptic, bool replay, double grip_force,
                                const Vector3& reference_offset) {
  haptic_ = &haptic;
  replay_ = replay;
  replay_tau_ = 0.0;
  grip_force_ = grip_force;
  if (haptic.set_reference_offset(reference_offset) != Status::Ok) return Status::InvalidInput;
  return haptic.reset(state.pose);
}

PrimitiveStop RunningManipulate::step(const ArmState& state, double dt, ArmCommand& command) {
  if (replay_) {
    const Trajectory& reference = haptic_->trajectory();
    Vector6 unused;
    haptic_->sample_reference(replay_tau_, command.pose, unused);
    replay_tau_ = std::min(replay_tau_ + dt / reference.dt(), reference.last_index());
  } else if (haptic_->step(state.wrench, dt, command.pose) == Status::InvalidInput) {
    return PrimitiveStop::InvalidInput;
  }
  command.gripper = grip_force_;
  return PrimitiveStop::None;
}

bool RunningManipulate::finished() const {
  if (replay_) return replay_tau_ >= haptic_->trajectory().last_index();
  return haptic_->finished();
}

void RunningManipulate::explain(std::string& message) const {
  message.append(" manipulate: ");
  message.append(haptic_->fault());
}

PrimitiveStop RunningIdle::step(const ArmState& state, double dt, ArmCommand& command) {
  idle_.step(state, dt, command);
  return PrimitiveStop::None;
}

}  // namespace dlomimic
