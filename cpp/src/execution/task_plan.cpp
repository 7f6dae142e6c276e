#include "dlomimic/execution/task_plan.hpp"

#include <cmath>
#include <sstream>

#include "validate.hpp"

namespace dlomimic {

namespace {
void check_spec(const PrimitiveSpec& spec, std::size_t step, const char* arm, std::size_t chunks) {
  std::ostringstream where;
  where << "TaskPlan step " << step << " (" << arm << ", " << to_letter(spec.kind) << "): ";
  if (!spec.setpoint.allFinite() || std::abs(spec.setpoint.tail<4>().norm() - 1.0) > 1e-3) {
    throw ParameterError(where.str() + "set-point must be a finite pose with a unit quaternion");
  }
  if (spec.kind == Primitive::Manipulate &&
      (spec.chunk < 0 || static_cast<std::size_t>(spec.chunk) >= chunks)) {
    std::ostringstream s;
    s << where.str() << "chunk index " << spec.chunk << " is not in [0, " << chunks << ")";
    throw ParameterError(s.str());
  }
  if (spec.kind == Primitive::Grasp) require::positive(where.str() + "arc length to grasp", spec.arc_length, " m");
  if (spec.carry && (!spec.carry_to.allFinite() ||
                     std::abs(spec.carry_to.tail<4>().norm() - 1.0) > 1e-3)) {
    throw ParameterError(where.str() + "carry_to must be a finite pose with a unit quaternion");
  }
  require::non_negative(where.str() + "lift", spec.lift, " m");
}
}  // namespace

void TaskPlan::validate() const {
  if (steps.empty()) throw ParameterError("TaskPlan has no steps");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const TaskStep& s = steps[i];
    if (!is_admissible_state(s.left.kind, s.right.kind)) {
      throw ParameterError("TaskPlan step " + std::to_string(i) + ": inadmissible combined state " +
                           state_name(s.left.kind, s.right.kind));
    }
    if (i > 0) {
      const TaskStep& p = steps[i - 1];
      if (!is_admissible_transition(p.left.kind, p.right.kind, s.left.kind, s.right.kind)) {
        throw ParameterError("TaskPlan step " + std::to_string(i) + ": inadmissible transition " +
                             state_name(p.left.kind, p.right.kind) + " -> " +
                             state_name(s.left.kind, s.right.kind));
      }
    }
    check_spec(s.left, i, "left", chunks.size());
    check_spec(s.right, i, "right", chunks.size());
  }
}

}  // namespace dlomimic
