#include "dlomimic/execution/task_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <variant>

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
    case RunReason::MarkerNotFound: return "marker_not_found";
    case RunReason::Interrupted: return "interrupted";
  }
  return "?";
}

void TaskRunnerParams::validate() const {
  admittance.validate();
  if (!look_offset.allFinite()) {
    throw ParameterError("TaskRunnerParams.look_offset must be finite");
  }
  grasp.validate();
  support.validate();
  idle.validate();
  grip_check.validate("TaskRunnerParams.grip_check");
  require::positive("TaskRunnerParams.manipulate_grip_force", manipulate_grip_force, " N");
  require::positive("TaskRunnerParams.timeout", timeout, " s");
  require::that(block_capacity >= 1, "TaskRunnerParams.block_capacity", block_capacity, ">= 1");
  require::that(grasp_retries >= 0, "TaskRunnerParams.grasp_retries", grasp_retries, ">= 0");
  require::non_negative("TaskRunnerParams.retry_backoff", retry_backoff, " m");
  internal_force_band.validate("TaskRunnerParams.internal_force_band");
  settle.validate("TaskRunnerParams.settle");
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
bool is_support(const PrimitiveSpec& spec) { return std::holds_alternative<SupportSpec>(spec); }
bool is_grasp(const PrimitiveSpec& spec) { return std::holds_alternative<GraspSpec>(spec); }
RunReason reason_of(PrimitiveStop stop) {
  switch (stop) {
    case PrimitiveStop::GraspFailed: return RunReason::GraspFailed;
    case PrimitiveStop::SupportLost: return RunReason::SupportLost;
    case PrimitiveStop::InvalidInput: return RunReason::InvalidInput;
    case PrimitiveStop::None: break;
  }
  return RunReason::CyclesDone;
}
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;
}  // namespace

TaskRunner::TaskRunner(RobotInterface& robot, TaskPlan plan, const TaskRunnerParams& params)
    : robot_(robot),
      plan_(std::move(plan)),
      params_(params),
      grasp_{RunningGrasp(params.grasp, params.grip_check), RunningGrasp(params.grasp, params.grip_check)},
      support_{RunningSupport(params.support, params.grip_check),
               RunningSupport(params.support, params.grip_check)},
      idle_{RunningIdle(params.idle), RunningIdle(params.idle)},
      look_{IdlePrimitive(params.idle), IdlePrimitive(params.idle)},
      block_(std::max(params.block_capacity, 1), /*with_step=*/true) {
  params_.validate();
  plan_.validate();
  force_regulator_ = InternalForceRegulator(params_.internal_force_band);  // validated: names the field
  for (const Trajectory& chunk : plan_.chunks) {
    haptic_.push_back(std::make_unique<HapticPrimitive>(chunk, params_.admittance, params_.time_warp, 0,
                                                          params_.settle));
  }
  step_times_.assign(plan_.steps.size(), std::numeric_limits<double>::quiet_NaN());
  message_.reserve(512);
  target_.fill(Vector7::Zero());
  grasp_offset_.fill(Vector3::Zero());
}

Vector3 TaskRunner::reference_offset() const {
  if (!params_.register_references) return Vector3::Zero();
  return Vector3(first_grasp_offset_.x(), first_grasp_offset_.y(), 0.0);
}

const GraspSpec* TaskRunner::pending_grasp() const {
  return std::get_if<GraspSpec>(&spec_of(plan_.steps[static_cast<std::size_t>(step_)], pending_arm_));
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
  if (!is_grasp(spec_of(plan_.steps[static_cast<std::size_t>(step_)], arm))) return Status::InvalidInput;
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
      if (!is_support(spec)) continue;
      if (start_primitive(a, spec, robot_.state(arm)) != Status::Ok) {
        return fail(RunReason::InvalidInput, "support rejected its start state");
      }
      moving = moving || !active_[a]->finished();
    }
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(idx(arm));
      const ArmState& state = robot_.state(arm);
      command_[a].pose = state.pose;
      command_[a].gripper = state.gripper_command;
      looking_[a] = false;
      if (is_grasp(spec_of(step, arm)) &&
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
        look_[a].reset(state, look);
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
    if (is_grasp(spec_of(step, arm)) && !have_target_[a]) {
      pending_arm_ = arm;
      return RunReason::NeedGraspTarget;
    }
  }
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(idx(arm));
    if (retrying_arm_ >= 0 && static_cast<int>(a) != retrying_arm_) continue;  // runs on
    const PrimitiveSpec& spec = spec_of(step, arm);
    const ArmState& state = robot_.state(arm);
    command_[a].pose = state.pose;
    command_[a].gripper = state.gripper_command;
    const Status status = is_support(spec) ? Status::Ok : start_primitive(a, spec, state);  // S: stage 1
    if (status == Status::InvalidInput) {
      return fail(RunReason::InvalidInput, "a primitive rejected its start state or set-point");
    }
  }
  have_target_.fill(false);
  retrying_arm_ = -1;
  if (!(step_times_[static_cast<std::size_t>(step_)] == step_times_[static_cast<std::size_t>(step_)])) {
    step_times_[static_cast<std::size_t>(step_)] = robot_.time();
  }
  entered_ = true;
  return RunReason::CyclesDone;
}

Status TaskRunner::start_primitive(std::size_t a, const PrimitiveSpec& spec, const ArmState& state) {
  return std::visit(
      Overloaded{
          [&](const GraspSpec& grasp) {
            active_[a] = &grasp_[a];
            grasp_offset_[a] = target_[a].head<3>() - grasp.grasp_pose.head<3>();
            if (first_grasp_step_ < 0 || first_grasp_step_ == step_) {  // a retry looks again
              first_grasp_step_ = step_;
              first_grasp_offset_ = grasp_offset_[a];
            }
            return grasp_[a].start(state, grasp, target_[a], params_.carry_mode());
          },
          [&](const SupportSpec& support) {
            active_[a] = &support_[a];
            force_regulator_.reset();  // from the measured pose, which holds the last offset
            return support_[a].start(state, support, params_.carry_mode());
          },
          [&](const ManipulateSpec& manipulate) {
            active_[a] = &manipulate_[a];
            return manipulate_[a].start(state, *haptic_[static_cast<std::size_t>(manipulate.chunk)],
                                        params_.replay, params_.manipulate_grip_force, reference_offset());
          },
          [&](const IdleSpec& idle) {
            active_[a] = &idle_[a];
            return idle_[a].start(state, idle);
          }},
      spec);
}

void TaskRunner::retry_grasp(std::size_t a, const ArmState& state) {
  const Arm arm = a == 0 ? Arm::Left : Arm::Right;
  ++grasp_attempt_;
  std::snprintf(retry_failure_, sizeof retry_failure_, "%s grasp failed: %s", to_string(arm),
                grasp_[a].motion().failure());
  Vector7 back = normalized_pose(state.pose);
  Vector3 offset = params_.look_offset;
  if (arm == Arm::Right) offset.y() = -offset.y();
  back.head<3>() += offset + Vector3(0.0, 0.0, params_.retry_backoff);
  look_[a].reset(state, back);  // opens the gripper, retreats, moves to `back`
  looking_[a] = true;
  looking_[1 - a] = false;
  presenting_ = true;
  entered_ = false;  // then: the new look (NeedGraspTarget), and only this arm's grasp restarts
  retrying_arm_ = static_cast<int>(a);
}

void TaskRunner::regulate_internal_force(const TaskStep& step, double dt) {
  yielding_arm_ = -1;
  if (!params_.internal_force_band.enabled) return;
  for (Arm arm : kArms) {
    if (is_support(spec_of(step, arm))) yielding_arm_ = idx(arm);
  }
  if (yielding_arm_ < 0) return;
  const ArmState& left = robot_.state(Arm::Left);
  const ArmState& right = robot_.state(Arm::Right);
  // Measured holding, not the runner's: a hand that lets go while the Support presents the tube
  // still holds it until its fingers have opened.
  const bool both_hold = params_.grip_check.holds(left) && params_.grip_check.holds(right);
  force_regulator_.step(both_hold ? internal_force(left, right) : std::numeric_limits<double>::quiet_NaN(), dt);
}

bool TaskRunner::step_finished() const {
  return active_[0]->finished() && active_[1]->finished();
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
  const TaskStep& step = plan_.steps[static_cast<std::size_t>(step_)];
  force_stats_.record(robot_.state(Arm::Left), robot_.state(Arm::Right), {kind_of(step.left), kind_of(step.right)},
                      holds_tube(0) && holds_tube(1), last_time_, step_);
}

bool TaskRunner::holds_tube(std::size_t a) const {
  const PrimitiveSpec& spec = a == 0 ? plan_.steps[static_cast<std::size_t>(step_)].left
                                     : plan_.steps[static_cast<std::size_t>(step_)].right;
  if (presenting_ && !is_support(spec)) return false;  // waits or clears the view for its look
  return active_[a] != nullptr && active_[a]->holds_tube();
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
    regulate_internal_force(step, dt);
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(idx(arm));
      const PrimitiveSpec& spec = spec_of(step, arm);
      const ArmState& state = robot_.state(arm);
      ArmCommand& cmd = command_[a];
      if (presenting_ && !is_support(spec)) {  // waits / clears the view
        if (looking_[a]) look_[a].step(state, dt, cmd);
        robot_.command_pose(arm, cmd.pose);
        robot_.command_gripper(arm, cmd.gripper);
        continue;
      }
      ArmPrimitive& primitive = *active_[a];
      const PrimitiveStop stop = primitive.step(state, dt, cmd);
      if (stop == PrimitiveStop::GraspFailed && grasp_attempt_ < params_.grasp_retries) {
        retry_grasp(a, state);
      } else if (stop != PrimitiveStop::None) {
        message_.assign(to_string(arm));
        primitive.explain(message_);
        terminal_ = true;
        terminal_reason_ = reason_of(stop);
        return terminal_reason_;
      }
      if (primitive.kind() == Primitive::Manipulate) {
        const double f = state.wrench.head<3>().norm();
        if (f > peak_force_[a]) peak_force_[a] = f;
      }
      if (idx(arm) == yielding_arm_) {
        cmd.pose.head<3>() += force_regulator_.displacement(state, robot_.state(arm == Arm::Left ? Arm::Right : Arm::Left));
      }
      robot_.command_pose(arm, cmd.pose);
      robot_.command_gripper(arm, cmd.gripper);
    }
    const Status status = robot_.step();
    ++cycles_;
    const bool finite = state_finite();
    if (finite) record();
    if (status == Status::SafetyStop) {
      const double left = robot_.state(Arm::Left).wrench.head<3>().norm();
      const double right = robot_.state(Arm::Right).wrench.head<3>().norm();
      safety_stop_.step = step_;
      safety_stop_.arm = right > left ? Arm::Right : Arm::Left;
      safety_stop_.force = std::max(left, right);
      safety_stop_.time = robot_.time();
    }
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
      bool done = (!looking_[0] || look_[0].finished()) && (!looking_[1] || look_[1].finished());
      for (Arm arm : kArms) {
        const std::size_t a = static_cast<std::size_t>(idx(arm));
        if (is_support(spec_of(step, arm)) && !active_[a]->finished()) done = false;
      }
      if (done) {
        presenting_ = false;
        entered_ = false;  // stage 2: vision, then the grasp
      }
    } else if (step_finished()) {
      entered_ = false;
      support_started_ = false;
      grasp_attempt_ = 0;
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
