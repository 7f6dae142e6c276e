#include "dlomimic/execution/idle_primitive.hpp"

#include <algorithm>
#include <cmath>

#include "validate.hpp"

namespace dlomimic {

const char* to_string(IdlePrimitive::Phase phase) {
  switch (phase) {
    case IdlePrimitive::Phase::Release: return "release";
    case IdlePrimitive::Phase::Retreat: return "retreat";
    case IdlePrimitive::Phase::Move: return "move";
    case IdlePrimitive::Phase::Down: return "down";
    case IdlePrimitive::Phase::Hold: return "hold";
  }
  return "?";
}

void IdleParams::validate() const {
  require::non_negative("IdleParams.release_time", release_time, " s");
  require::non_negative("IdleParams.transfer_clearance", transfer_clearance, " m");
  require::non_negative("IdleParams.retreat", retreat, " m");
  motion.validate("IdleParams.motion");
}

IdlePrimitive::IdlePrimitive(const IdleParams& params) : params_(params) { params_.validate(); }

void IdlePrimitive::enter(Phase phase, const Vector7& from) {
  phase_ = phase;
  phase_time_ = 0.0;
  hold_ = from;
  if (phase == Phase::Retreat) {
    const Quaternion q(from[3], from[4], from[5], from[6]);
    Vector7 back = from;
    back.head<3>() -= params_.retreat * (q.normalized() * Vector3::UnitZ());
    motion_.plan(from, back, params_.motion);
  } else if (phase == Phase::Move && (from.head<2>() - rest_.head<2>()).norm() < 0.02) {
    motion_.plan(from, rest_, params_.motion);  // no crossing: straight to rest
    phase_ = Phase::Down;
  } else if (phase == Phase::Move) {
    Vector7 above = rest_;
    above[2] = std::max(from[2], rest_[2]) + params_.transfer_clearance;
    motion_.plan(from, above, params_.motion);
  } else if (phase == Phase::Down) {
    motion_.plan(from, rest_, params_.motion);
  }
}

Status IdlePrimitive::reset(const ArmState& state, const Vector7& rest) {
  const bool ok = state.pose.allFinite() && rest.allFinite() &&
                  std::abs(rest.tail<4>().norm() - 1.0) < 1e-3;
  rest_ = ok ? normalized_pose(rest) : state.pose;
  const bool holding = state.gripper_command > 0.0 || state.grasp_point > 0.0;
  if (!state.pose.allFinite()) {
    phase_ = Phase::Hold;
    return Status::InvalidInput;
  }
  const Vector7 start = normalized_pose(state.pose);
  const double angle = Quaternion(start[3], start[4], start[5], start[6])
                           .angularDistance(Quaternion(rest_[3], rest_[4], rest_[5], rest_[6]));
  if (holding) {
    enter(Phase::Release, state.pose);
  } else if ((start.head<3>() - rest_.head<3>()).norm() < 1e-3 && angle < 1e-3) {
    enter(Phase::Hold, rest_);  // already at rest
  } else {
    enter(Phase::Move, state.pose);
  }
  return ok ? Status::Ok : Status::InvalidInput;
}

Status IdlePrimitive::step(const ArmState& /*state*/, double dt, ArmCommand& command) {
  if (!std::isfinite(dt) || dt <= 0.0) return Status::InvalidInput;
  command.gripper = 0.0;
  phase_time_ += dt;
  switch (phase_) {
    case Phase::Release:
      command.pose = hold_;
      if (phase_time_ >= params_.release_time) {
        if (params_.retreat > 0.0) enter(Phase::Retreat, hold_); else enter(Phase::Move, hold_);
      }
      return Status::Ok;
    case Phase::Retreat:
    case Phase::Move:
    case Phase::Down:
      command.pose = motion_.sample(phase_time_);
      if (phase_time_ >= motion_.duration()) {
        const Vector7 reached = motion_.goal();
        if (phase_ == Phase::Retreat) enter(Phase::Move, reached);
        else if (phase_ == Phase::Move) enter(Phase::Down, reached);
        else enter(Phase::Hold, reached);
      }
      return phase_ == Phase::Hold ? Status::Finished : Status::Ok;
    case Phase::Hold:
      command.pose = rest_;
      return Status::Finished;
  }
  return Status::Ok;
}

}  // namespace dlomimic
