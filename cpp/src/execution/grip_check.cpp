#include "dlomimic/execution/grip_check.hpp"

#include <sstream>

#include "dlomimic/error.hpp"

namespace dlomimic {

void GripCheck::validate(const char* owner) const {
  std::ostringstream s;
  if (!(std::isfinite(tube_diameter) && tube_diameter > 0.0)) {
    s << owner << ".tube_diameter must be finite and > 0 m, got " << tube_diameter;
    throw ParameterError(s.str());
  }
  if (!(std::isfinite(opening_tolerance) && opening_tolerance > 0.0 && opening_tolerance < tube_diameter)) {
    s << owner << ".opening_tolerance must be finite, > 0 m and < tube_diameter (" << tube_diameter
      << " m; else a fully closed gripper would count as holding), got " << opening_tolerance;
    throw ParameterError(s.str());
  }
}

}  // namespace dlomimic
