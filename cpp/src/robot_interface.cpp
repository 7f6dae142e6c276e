#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

const char* to_string(Arm arm) { return arm == Arm::Left ? "left" : "right"; }

Arm arm_from_name(const std::string& name) {
  if (name == "left") return Arm::Left;
  if (name == "right") return Arm::Right;
  throw ParameterError("unknown arm '" + name + "'; valid arms are 'left', 'right'");
}

}  // namespace dlomimic
