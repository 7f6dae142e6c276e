#include "dlomimic/execution/task_plan.hpp"

#include <cmath>
#include <sstream>

#include "validate.hpp"

namespace dlomimic {

namespace {
void check_pose(const std::string& where, const char* name, const Vector7& pose) {
  if (!pose.allFinite() || std::abs(pose.tail<4>().norm() - 1.0) > 1e-3) {
    throw ParameterError(where + name + " must be a finite pose with a unit quaternion");
  }
}

// One check per primitive kind; `where` names the step, the arm and the kind.
void check(const GraspSpec& spec, const std::string& where, std::size_t /*chunks*/) {
  check_pose(where, "grasp_pose", spec.grasp_pose);
  require::positive(where + "arc length to grasp", spec.arc_length, " m");
  if (spec.carry_to) check_pose(where, "carry_to", *spec.carry_to);
}
void check(const SupportSpec& spec, const std::string& where, std::size_t /*chunks*/) {
  if (!spec.motion) return;
  check_pose(where, "motion start", spec.motion->start);
  check_pose(where, "motion end", spec.motion->end);
}
void check(const ManipulateSpec& spec, const std::string& where, std::size_t chunks) {
  if (spec.chunk < 0 || static_cast<std::size_t>(spec.chunk) >= chunks) {
    std::ostringstream s;
    s << where << "chunk index " << spec.chunk << " is not in [0, " << chunks << ")";
    throw ParameterError(s.str());
  }
}
void check(const IdleSpec& spec, const std::string& where, std::size_t /*chunks*/) {
  check_pose(where, "rest pose", spec.rest);
}

void check_spec(const PrimitiveSpec& spec, std::size_t step, const char* arm, std::size_t chunks) {
  std::ostringstream where;
  where << "TaskPlan step " << step << " (" << arm << ", " << to_letter(kind_of(spec)) << "): ";
  std::visit([&](const auto& s) { check(s, where.str(), chunks); }, spec);
}
}  // namespace

void TaskPlan::validate() const {
  if (steps.empty()) throw ParameterError("TaskPlan has no steps");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const TaskStep& s = steps[i];
    const Primitive left = kind_of(s.left), right = kind_of(s.right);
    if (!is_admissible_state(left, right)) {
      throw ParameterError("TaskPlan step " + std::to_string(i) + ": inadmissible combined state " +
                           state_name(left, right));
    }
    if (i > 0) {
      const Primitive prev_left = kind_of(steps[i - 1].left), prev_right = kind_of(steps[i - 1].right);
      if (!is_admissible_transition(prev_left, prev_right, left, right)) {
        throw ParameterError("TaskPlan step " + std::to_string(i) + ": inadmissible transition " +
                             state_name(prev_left, prev_right) + " -> " + state_name(left, right));
      }
    }
    check_spec(s.left, i, "left", chunks.size());
    check_spec(s.right, i, "right", chunks.size());
  }
}

}  // namespace dlomimic
