#include "dlomimic/execution/internal_force_regulator.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "validate.hpp"

namespace dlomimic {

void InternalForceBand::validate(const char* owner) const {
  const std::string name(owner);
  require::that(std::isfinite(lower), name + ".lower", lower, "finite [N]");
  require::that(std::isfinite(upper) && upper >= lower, name + ".upper", upper,
                "finite and >= lower (" + require::format(lower) + " N)");
  require::positive(name + ".gain", gain, " m/(N s)");
  require::positive(name + ".max_offset", max_offset, " m");
  require::positive(name + ".max_speed", max_speed, " m/s");
}

InternalForceRegulator::InternalForceRegulator(const InternalForceBand& band) : band_(band) {
  band_.validate("InternalForceRegulator.band");
}

double InternalForceRegulator::step(double internal_force, double dt) {
  if (std::isnan(internal_force) || !(dt > 0.0) || !std::isfinite(dt)) return offset_;
  const double beyond = internal_force - std::clamp(internal_force, band_.lower, band_.upper);
  const double rate = std::clamp(band_.gain * beyond, -band_.max_speed, band_.max_speed);
  offset_ = std::clamp(offset_ + rate * dt, -band_.max_offset, band_.max_offset);
  peak_offset_ = std::max(peak_offset_, std::abs(offset_));
  return offset_;
}

Vector3 InternalForceRegulator::displacement(const ArmState& yielding, const ArmState& other) const {
  const Vector3 towards = other.pose.head<3>() - yielding.pose.head<3>();
  const double distance = towards.norm();
  if (!(distance >= 1e-3)) return Vector3::Zero();
  return (offset_ / distance) * towards;
}

}  // namespace dlomimic
