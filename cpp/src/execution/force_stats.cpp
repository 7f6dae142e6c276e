#include "dlomimic/execution/force_stats.hpp"

#include <cmath>

namespace dlomimic {

double internal_force(const ArmState& left, const ArmState& right) {
  const Vector3 d = left.pose.head<3>() - right.pose.head<3>();
  const double distance = d.norm();
  if (!(distance >= 1e-3)) return std::numeric_limits<double>::quiet_NaN();
  const Vector3 u = d / distance;
  return -0.5 * (left.wrench.head<3>() - right.wrench.head<3>()).dot(u);
}

void ForceStats::record(const ArmState& left, const ArmState& right, const std::array<Primitive, 2>& kinds,
                        bool holding, double t, int step) {
  const std::array<const ArmState*, 2> states = {&left, &right};
  for (std::size_t a = 0; a < 2; ++a) {
    double& peak = peak_[a][static_cast<std::size_t>(kinds[a])];
    const double f = states[a]->wrench.head<3>().norm();
    if (!(f <= peak)) peak = f;  // also the first sample (peak NaN)
  }
  if (!holding) return;
  const double f_int = internal_force(left, right);
  if (std::isfinite(f_int) && !(std::abs(f_int) <= std::abs(internal_peak_))) {
    internal_peak_ = f_int;
    internal_peak_time_ = t;
    internal_peak_step_ = step;
  }
}

}  // namespace dlomimic
