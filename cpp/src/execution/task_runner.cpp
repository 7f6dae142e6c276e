#include "dlomimic/execution/task_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "validate.hpp"

namespace dlomimic {

const char* to_string(RunReason reason) {
  switch (reason) {
    case RunReason::NeedGraspTarget: return "need_grasp_target";
    case RunReason::BlockFull: return "block_full";
    case RunReason::CyclesDone: return "cycles_done";
    case RunReason::Done: return "done";
    case RunReason::Timeout: return "timeout";
    case RunReason::SafetyStop: return "safety_stop";
    case RunReason::PhysicsError: return "physics_error";
    case RunReason::InvalidInput: return "invalid_input";
    case RunReason::GraspFailed: return "grasp_failed";
    case RunReason::SupportLost: return "support_lost";
    case RunReason::RobotFault: return "robot_fault";
  }
  return "?";
}

void TaskRunnerParams::validate() const {
  admittance.validate();
  if (!look_offset.allFinite()) {
    throw ParameterError("TaskRunnerParams.look_offset must be finite");
  }
  TimeWarp(delta_tau, delta_tau_min, p_tau);  // throws ParameterError naming the field
  grasp.validate();
  support.validate();
  idle.validate();
  grip_check.validate("TaskRunnerParams.grip_check");
  require::positive("TaskRunnerParams.manipulate_grip_force", manipulate_grip_force, " N");
  require::positive("TaskRunnerParams.timeout", timeout, " s");
  require::that(block_capacity >= 1, "TaskRunnerParams.block_capacity", block_capacity, ">= 1");
  if (!base_pose.allFinite() || std::abs(base_pose.tail<4>().norm() - 1.0) > 1e-3) {
    throw ParameterError("TaskRunnerParams.base_pose must be a finite pose with a unit quaternion");
  }
}

const std::vector<std::string>& TaskRunner::stream_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all;
    for (const StreamSpec& spec : kRecordedStreams) all.emplace_back(spec.name);
    all.emplace_back(kStepStream.name);
    return all;
  }();
  return names;
}

namespace {
int idx(Arm arm) { return static_cast<int>(arm); }
const PrimitiveSpec& spec_of(const TaskStep& step, Arm arm) {
  return arm == Arm::Left ? step.left : step.right;
}
// The start of a carry's demonstrated displacement (reference -> end). Relative carry: the
// reference itself, so the arm moves by the displacement from where it really is (`actual`).
// Absolute carry: the reference moved to `actual`'s position, so the displacement ends at the
// demonstrated end position (base frame); the rotation stays the demonstrated relative rotation.
Vector7 carry_start(const Vector7& reference, const Vector7& actual, bool absolute) {
  if (!absolute) return reference;
  Vector7 start = reference;
  start.head<3>() = actual.head<3>();
  return start;
}
}  // namespace

TaskRunner::TaskRunner(RobotInterface& robot, TaskPlan plan, const TaskRunnerParams& params)
    : robot_(robot),
      plan_(std::move(plan)),
      params_(params),
      support_{SupportPrimitive(params.support, params.grip_check),
               SupportPrimitive(params.support, params.grip_check)},
      idle_{IdlePrimitive(params.idle), IdlePrimitive(params.idle)},
      grasp_{GraspMotion(params.grasp, params.grip_check), GraspMotion(params.grasp, params.grip_check)},
      block_(std::max(params.block_capacity, 1), /*with_step=*/true) {
  params_.validate();
  plan_.validate();
  const TimeWarp warp(params_.delta_tau, params_.delta_tau_min, params_.p_tau);
  for (const Trajectory& chunk : plan_.chunks) {
    haptic_.push_back(std::make_unique<HapticPrimitive>(chunk, params_.admittance, warp));
  }
  step_times_.assign(plan_.steps.size(), std::numeric_limits<double>::quiet_NaN());
  message_.reserve(512);
  target_.fill(Vector7::Zero());
}

const PrimitiveSpec& TaskRunner::pending_grasp() const {
  return spec_of(plan_.steps[static_cast<std::size_t>(step_)], pending_arm_);
}

double TaskRunner::elapsed() const { return started_ ? robot_.time() - t0_ : 0.0; }

RunReason TaskRunner::fail(RunReason reason, const char* what) {
  terminal_ = true;
  terminal_reason_ = reason;
  message_.assign(what, std::min<std::size_t>(std::char_traits<char>::length(what), 500));
  return reason;
}

Status TaskRunner::set_grasp_target(Arm arm, const Vector7& pose) {
  if (step_ >= static_cast<int>(plan_.steps.size()) || entered_) return Status::InvalidInput;
  if (spec_of(plan_.steps[static_cast<std::size_t>(step_)], arm).kind != Primitive::Grasp) {
    return Status::InvalidInput;
  }
  if (!pose.allFinite() || std::abs(pose.tail<4>().norm() - 1.0) > 1e-3) return Status::InvalidInput;
  target_[static_cast<std::size_t>(idx(arm))] = normalized_pose(pose);
  have_target_[static_cast<std::size_t>(idx(arm))] = true;
  return Status::Ok;
}

RunReason TaskRunner::enter_step() {
  const TaskStep& step = plan_.steps[static_cast<std::size_t>(step_)];
  // Stage 1: the supporting arm first repeats its demonstrated motion (presenting the tube) while
  // the grasping arm waits; the vision looks only once the tube is where it will be grasped.
  if (!support_started_) {
    support_started_ = true;
    bool moving = false;
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(idx(arm));
      const PrimitiveSpec& spec = spec_of(step, arm);
      if (spec.kind != Primitive::Support) continue;
      const ArmState& state = robot_.state(arm);
      const Status s =
          spec.carry ? support_[a].reset(state, carry_start(spec.setpoint, state.pose, params_.absolute_carry),
                                         spec.carry_to)
                     : support_[a].reset(state);
      if (s != Status::Ok) return fail(RunReason::InvalidInput, "support rejected its start state");
      moving = moving || !support_[a].finished();
    }
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(idx(arm));
      const ArmState& state = robot_.state(arm);
      command_[a].pose = state.pose;
      command_[a].gripper = state.gripper_command;
      looking_[a] = false;
      if (spec_of(step, arm).kind == Primitive::Grasp &&
          (params_.look_offset.norm() > 0.0 || state.gripper_command > 0.0 || state.grasp_point > 0.0)) {
        // Clear the view with the Idle primitive: a re-grasping arm that still holds the tube
        // releases and retreats first; then it moves to the look pose.
        Vector7 look = normalized_pose(state.pose);
        Vector3 offset = params_.look_offset;
        if (arm == Arm::Right) offset.y() = -offset.y();
        look.head<3>() += offset;
        if (state.gripper_command > 0.0 || state.grasp_point > 0.0) {
          const Quaternion q(look[3], look[4], look[5], look[6]);
          look.head<3>() -= params_.idle.retreat * (q * Vector3::UnitZ());
        }
        idle_[a].reset(state, look);
        looking_[a] = true;
        moving = true;
      }
    }
    if (moving) {
      presenting_ = true;
      return RunReason::CyclesDone;
    }
  }
  if (presenting_) return RunReason::CyclesDone;
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(idx(arm));
    if (spec_of(step, arm).kind == Primitive::Grasp && !have_target_[a]) {
      pending_arm_ = arm;
      return RunReason::NeedGraspTarget;
    }
  }
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(idx(arm));
    const PrimitiveSpec& spec = spec_of(step, arm);
    const ArmState& state = robot_.state(arm);
    command_[a].pose = state.pose;
    command_[a].gripper = state.gripper_command;
    Status status = Status::Ok;
    switch (spec.kind) {
      case Primitive::Grasp:
        status = spec.carry ? grasp_[a].reset(state, target_[a], spec.arc_length,
                                              carry_start(spec.setpoint, target_[a], params_.absolute_carry),
                                              spec.carry_to)
                            : grasp_[a].reset(state, target_[a], spec.arc_length);
        break;
      case Primitive::Support: break;  // started in stage 1
      case Primitive::Idle: status = idle_[a].reset(state, spec.setpoint); break;
      case Primitive::Manipulate:
        status = haptic_[static_cast<std::size_t>(spec.chunk)]->reset(state.pose);
        replay_tau_[a] = 0.0;
        break;
    }
    if (status == Status::InvalidInput) {
      return fail(RunReason::InvalidInput, "a primitive rejected its start state or set-point");
    }
  }
  have_target_.fill(false);
  if (!(step_times_[static_cast<std::size_t>(step_)] == step_times_[static_cast<std::size_t>(step_)])) {
    step_times_[static_cast<std::size_t>(step_)] = robot_.time();
  }
  entered_ = true;
  return RunReason::CyclesDone;
}

bool TaskRunner::step_finished() const {
  const TaskStep& step = plan_.steps[static_cast<std::size_t>(step_)];
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(idx(arm));
    const PrimitiveSpec& spec = spec_of(step, arm);
    switch (spec.kind) {
      case Primitive::Grasp: if (!grasp_[a].finished()) return false; break;
      case Primitive::Support: if (!support_[a].finished()) return false; break;
      case Primitive::Idle: if (!idle_[a].finished()) return false; break;
      case Primitive::Manipulate:
        if (params_.replay) {
          if (replay_tau_[a] < plan_.chunks[static_cast<std::size_t>(spec.chunk)].last_index()) return false;
        } else if (!haptic_[static_cast<std::size_t>(spec.chunk)]->finished()) {
          return false;
        }
        break;
    }
  }
  return true;
}

bool TaskRunner::state_finite() {
  for (Arm arm : kArms) {
    const ArmState& s = robot_.state(arm);
    const char* field = !s.pose.allFinite()                  ? "pose"
                        : !s.wrench.allFinite()              ? "wrench"
                        : !std::isfinite(s.gripper_opening)  ? "gripper_opening"
                        : !std::isfinite(s.gripper_command)  ? "gripper_command"
                                                             : nullptr;
    if (field != nullptr) {
      std::snprintf(fault_text_, sizeof fault_text_,
                    "non-finite state: the %s arm's %s is not finite at t = %.3f s (that cycle is "
                    "not recorded)", to_string(arm), field, robot_.time());
      return false;
    }
  }
  return true;
}

void TaskRunner::record() {
  last_time_ = robot_.time();
  block_.record(robot_, params_.base_pose, step_);
}

RunReason TaskRunner::run(std::int64_t max_cycles, CyclePacer* pacer) {
  try {
    return run_cycles(max_cycles, pacer);
  } catch (...) {
    // A robot method threw (outside its contract; e.g. a Python robot): stop for good.
    terminal_ = true;
    terminal_reason_ = RunReason::RobotFault;
    message_.assign("the robot raised an exception; the runner is stopped");
    throw;
  }
}

RunReason TaskRunner::run_cycles(std::int64_t max_cycles, CyclePacer* pacer) {
  if (terminal_) return terminal_reason_;
  if (!started_) {
    started_ = true;
    t0_ = robot_.time();
    last_time_ = t0_;
  }
  const double dt = robot_.period();
  for (std::int64_t n = 0; n < max_cycles; ++n) {
    if (block_.size() >= block_.capacity()) return RunReason::BlockFull;
    if (!entered_) {
      if (!support_started_ &&
          !(step_times_[static_cast<std::size_t>(step_)] == step_times_[static_cast<std::size_t>(step_)])) {
        step_times_[static_cast<std::size_t>(step_)] = robot_.time();
      }
      const RunReason r = enter_step();
      if (r != RunReason::CyclesDone) return r;
    }
    const TaskStep& step = plan_.steps[static_cast<std::size_t>(step_)];
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(idx(arm));
      const PrimitiveSpec& spec = spec_of(step, arm);
      const ArmState& state = robot_.state(arm);
      ArmCommand& cmd = command_[a];
      if (presenting_ && spec.kind != Primitive::Support) {  // waits / clears the view
        if (looking_[a]) idle_[a].step(state, dt, cmd);
        robot_.command_pose(arm, cmd.pose);
        robot_.command_gripper(arm, cmd.gripper);
        continue;
      }
      switch (spec.kind) {
        case Primitive::Grasp:
          grasp_[a].step(state, dt, cmd);
          if (grasp_[a].failed()) {
            message_.assign(to_string(arm));
            message_.append(" grasp failed: ");
            message_.append(grasp_[a].failure());
            terminal_ = true;
            terminal_reason_ = RunReason::GraspFailed;
            return terminal_reason_;
          }
          break;
        case Primitive::Support:
          support_[a].step(state, dt, cmd);
          if (support_[a].lost()) {
            message_.assign(to_string(arm));
            message_.append(" arm lost the tube while supporting");
            terminal_ = true;
            terminal_reason_ = RunReason::SupportLost;
            return terminal_reason_;
          }
          break;
        case Primitive::Idle: idle_[a].step(state, dt, cmd); break;
        case Primitive::Manipulate: {
          HapticPrimitive& h = *haptic_[static_cast<std::size_t>(spec.chunk)];
          if (params_.replay) {
            const Trajectory& ref = plan_.chunks[static_cast<std::size_t>(spec.chunk)];
            Vector6 unused;
            ref.sample(replay_tau_[a], cmd.pose, unused);
            replay_tau_[a] = std::min(replay_tau_[a] + dt / ref.dt(), ref.last_index());
          } else if (h.step(state.wrench, dt, cmd.pose) == Status::InvalidInput) {
            message_.assign(to_string(arm));
            message_.append(" manipulate: ");
            message_.append(h.fault());
            terminal_ = true;
            terminal_reason_ = RunReason::InvalidInput;
            return terminal_reason_;
          }
          cmd.gripper = params_.manipulate_grip_force;
          const double f = state.wrench.head<3>().norm();
          if (f > peak_force_[a]) peak_force_[a] = f;
          break;
        }
      }
      robot_.command_pose(arm, cmd.pose);
      robot_.command_gripper(arm, cmd.gripper);
    }
    const Status status = robot_.step();
    ++cycles_;
    const bool finite = state_finite();
    if (finite) record();
    if (status == Status::SafetyStop || status == Status::PhysicsError) {
      message_.assign(robot_.fault());
      terminal_ = true;
      terminal_reason_ = status == Status::SafetyStop ? RunReason::SafetyStop : RunReason::PhysicsError;
      return terminal_reason_;
    }
    if (!finite) return fail(RunReason::RobotFault, fault_text_);
    if (pacer != nullptr && !pacer->finish_cycle()) {
      std::snprintf(fault_text_, sizeof fault_text_,
                    "deadline overrun of %.1f ms (max_overrun %.1f ms) in the cycle ending at "
                    "t = %.3f s", 1e3 * pacer->last_overrun(), 1e3 * pacer->max_overrun(), last_time_);
      return fail(RunReason::RobotFault, fault_text_);
    }
    if (presenting_) {
      bool done = (!looking_[0] || idle_[0].finished()) && (!looking_[1] || idle_[1].finished());
      for (Arm arm : kArms) {
        if (spec_of(step, arm).kind == Primitive::Support &&
            !support_[static_cast<std::size_t>(idx(arm))].finished()) done = false;
      }
      if (done) {
        presenting_ = false;
        entered_ = false;  // stage 2: vision, then the grasp
      }
    } else if (step_finished()) {
      entered_ = false;
      support_started_ = false;
      if (++step_ >= static_cast<int>(plan_.steps.size())) {
        step_ = static_cast<int>(plan_.steps.size()) - 1;
        terminal_ = true;
        terminal_reason_ = RunReason::Done;
        message_.assign("plan done");
        return terminal_reason_;
      }
    }
    if (elapsed() > params_.timeout) {
      return fail(RunReason::Timeout, "timeout: the execution took longer than params.timeout");
    }
  }
  return RunReason::CyclesDone;
}

}  // namespace dlomimic
