#include "dlomimic/execution/grip_check.hpp"

#include <cmath>
#include <string>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {

void GripCheck::validate(const char* owner) const {
  require::positive(std::string(owner) + ".tube_diameter", tube_diameter, " m");
  require::that(std::isfinite(opening_tolerance) && opening_tolerance > 0.0 && opening_tolerance < tube_diameter,
                std::string(owner) + ".opening_tolerance", opening_tolerance,
                "finite, > 0 m and < tube_diameter (" + require::format(tube_diameter) +
                    " m; else a fully closed gripper would count as holding)");
}

}  // namespace dlomimic
