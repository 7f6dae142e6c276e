#include "dlomimic/execution/grasp_motion.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "validate.hpp"

namespace dlomimic {

const char* to_string(GraspMotion::Phase phase) {
  switch (phase) {
    case GraspMotion::Phase::Approach: return "approach";
    case GraspMotion::Phase::Descend: return "descend";
    case GraspMotion::Phase::Close: return "close";
    case GraspMotion::Phase::Verify: return "verify";
    case GraspMotion::Phase::Lift: return "lift";
    case GraspMotion::Phase::Done: return "done";
    case GraspMotion::Phase::Failed: return "failed";
  }
  return "?";
}

void GraspMotionParams::validate() const {
  const std::pair<const char*, double> positive[] = {
      {"grip_force", grip_force}, {"close_time", close_time}, {"tolerance", tolerance}};
  const std::pair<const char*, double> non_negative[] = {
      {"approach", approach}, {"verify_time", verify_time}, {"lift", lift},
      {"settle_time", settle_time}, {"contact_force", contact_force}};
  for (const auto& [name, value] : positive) require::positive(std::string("GraspMotionParams.") + name, value);
  for (const auto& [name, value] : non_negative) {
    require::non_negative(std::string("GraspMotionParams.") + name, value);
  }
  motion.validate("GraspMotionParams.motion");
}

GraspMotion::GraspMotion(const GraspMotionParams& params, const GripCheck& grip_check)
    : params_(params), grip_check_(grip_check) {
  params_.validate();
  grip_check_.validate("GraspMotion.grip_check");
}

void GraspMotion::move(Phase phase, const Vector7& from, const Vector7& to) {
  phase_ = phase;
  phase_time_ = 0.0;
  hold_ = to;
  motion_.plan(from, to, params_.motion);
}

Status GraspMotion::reset(const ArmState& state, const Vector7& target, double arc_length) {
  measured_ = 0.0;
  gripper_ = 0.0;
  carry_pending_ = false;
  stopped_on_contact_ = false;
  contact_offset_ = 0.0;
  if (!state.pose.allFinite() || !target.allFinite() || !std::isfinite(arc_length) ||
      std::abs(target.tail<4>().norm() - 1.0) > 1e-3) {
    phase_ = Phase::Failed;
    failure_ = "invalid grasp target or state (not finite / not a unit quaternion)";
    hold_ = state.pose.allFinite() ? state.pose : hold_;
    return Status::InvalidInput;
  }
  failure_ = "";
  target_ = normalized_pose(target);
  arc_length_ = arc_length;
  const Quaternion q(target_[3], target_[4], target_[5], target_[6]);
  pregrasp_ = target_;
  pregrasp_.head<3>() -= params_.approach * (q * Vector3::UnitZ());
  move(Phase::Approach, state.pose, pregrasp_);
  carried_ = target_;
  carried_[2] += params_.lift;
  return Status::Ok;
}

Status GraspMotion::reset(const ArmState& state, const Vector7& target, double arc_length,
                          const Vector7& reference, const Vector7& reference_end) {
  const Status status = reset(state, target, arc_length);
  if (status != Status::Ok) return status;
  if (!reference.allFinite() || !reference_end.allFinite()) {
    phase_ = Phase::Failed;
    failure_ = "invalid carry reference (not finite)";
    return Status::InvalidInput;
  }
  const Vector7 r0 = normalized_pose(reference), r1 = normalized_pose(reference_end);
  const Quaternion q0(r0[3], r0[4], r0[5], r0[6]), q1(r1[3], r1[4], r1[5], r1[6]);
  const Quaternion qt(target_[3], target_[4], target_[5], target_[6]);
  const Quaternion q = ((q1 * q0.conjugate()) * qt).normalized();
  carried_.head<3>() = target_.head<3>() + (r1.head<3>() - r0.head<3>());
  carried_[2] += params_.lift;
  carried_[3] = q.w(); carried_[4] = q.x(); carried_[5] = q.y(); carried_[6] = q.z();
  return Status::Ok;
}

Status GraspMotion::step(const ArmState& state, double dt, ArmCommand& command) {
  if (!std::isfinite(dt) || dt <= 0.0) return Status::InvalidInput;
  phase_time_ += dt;
  const double settle = params_.settle_time;
  if (phase_ == Phase::Descend && params_.contact_force > 0.0 && state.pose.allFinite() &&
      state.wrench.head<3>().norm() > params_.contact_force) {
    // Touched: close where the hand is (measured position, the target's rotation).
    const Quaternion q(target_[3], target_[4], target_[5], target_[6]);
    contact_offset_ = (target_.head<3>() - state.pose.head<3>()).dot(q * Vector3::UnitZ());
    stopped_on_contact_ = true;
    carried_.head<3>() += state.pose.head<3>() - target_.head<3>();  // the lift/carry from there
    target_.head<3>() = state.pose.head<3>();
    phase_ = Phase::Close;
    phase_time_ = 0.0;
    gripper_ = params_.grip_force;
  }
  switch (phase_) {
    case Phase::Approach:
    case Phase::Descend:
    case Phase::Lift:
      command.pose = motion_.sample(phase_time_);
      command.gripper = gripper_;
      if (phase_time_ >= motion_.duration() + (phase_ == Phase::Lift ? 0.0 : settle)) {
        if (phase_ == Phase::Approach) {
          move(Phase::Descend, pregrasp_, target_);
        } else if (phase_ == Phase::Lift && carry_pending_) {
          carry_pending_ = false;
          move(Phase::Lift, raised_, carried_);
        } else if (phase_ == Phase::Descend) {
          phase_ = Phase::Close;
          phase_time_ = 0.0;
          gripper_ = params_.grip_force;
        } else {
          phase_ = Phase::Done;
        }
      }
      return phase_ == Phase::Done ? Status::Finished : Status::Ok;
    case Phase::Close:
      command.pose = target_;
      command.gripper = gripper_;
      if (phase_time_ >= params_.close_time) {
        phase_ = Phase::Verify;
        phase_time_ = 0.0;
      }
      return Status::Ok;
    case Phase::Verify: {
      command.pose = target_;
      command.gripper = gripper_;
      measured_ = state.grasp_point;
      // No contact sensing (NaN): the opening tells a grip on the tube, not where along it.
      const bool sensed = !std::isnan(measured_);
      const bool holding = sensed ? (std::isfinite(measured_) && measured_ > 0.0)
                                  : grip_check_.holding(state.gripper_opening);
      if (holding && (!sensed || std::abs(measured_ - arc_length_) <= params_.tolerance)) {
        const bool across = (carried_.head<2>() - target_.head<2>()).norm() > 1e-6;
        carry_pending_ = params_.lift_first && across && carried_[2] > target_[2] + 1e-6;
        if (carry_pending_) {
          raised_ = target_;
          raised_[2] = carried_[2];
          move(Phase::Lift, target_, raised_);
        } else if (!carried_.isApprox(target_, 1e-9)) {
          move(Phase::Lift, target_, carried_);
        } else {
          phase_ = Phase::Done;
        }
        return phase_ == Phase::Done ? Status::Finished : Status::Ok;
      }
      if (phase_time_ >= params_.verify_time) {
        phase_ = Phase::Failed;
        if (!sensed) {
          std::snprintf(failure_text_, sizeof failure_text_,
                        "no grasp point sensed and the gripper opening %.4f m is not the tube's "
                        "%.4f m +- %.4f m after %.2f s (closed on nothing, or still open)",
                        state.gripper_opening, grip_check_.tube_diameter,
                        grip_check_.opening_tolerance, params_.close_time + params_.verify_time);
        } else if (holding) {
          std::snprintf(failure_text_, sizeof failure_text_,
                        "grasped the tube at arc length %.4f m, expected %.4f m +- %.4f m",
                        measured_, arc_length_, params_.tolerance);
        } else {
          std::snprintf(failure_text_, sizeof failure_text_,
                        "the gripper closed on nothing: grasp point 0 after %.2f s (expected the "
                        "tube at arc length %.4f m)", params_.close_time + params_.verify_time,
                        arc_length_);
        }
        failure_ = failure_text_;
        return Status::InvalidInput;
      }
      return Status::Ok;
    }
    case Phase::Done:
      command.pose = hold_;
      command.gripper = gripper_;
      return Status::Finished;
    case Phase::Failed:
      command.pose = hold_;
      command.gripper = gripper_;
      return Status::InvalidInput;
  }
  return Status::Ok;
}

}  // namespace dlomimic
