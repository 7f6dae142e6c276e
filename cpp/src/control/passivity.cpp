#include "dlomimic/control/passivity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dlomimic {

double stiffness_potential(const AdmittanceParams& params, double s) {
  const double k = params.k;
  if (params.p_k <= 0.0) return 0.5 * k * s * s;
  // k_e(t) = k - p_k t until it reaches k_min at t = s_sat, then k_min.
  const double s_sat = (k - params.k_min) / params.p_k;
  const auto rising = [&](double t) { return 0.5 * k * t * t - params.p_k * t * t * t / 3.0; };
  if (s <= s_sat) return rising(s);
  return rising(s_sat) + 0.5 * params.k_min * (s * s - s_sat * s_sat);
}

double passivity_bound(const AdmittanceParams& params) {
  params.validate();
  if (params.p_m <= 0.0) return std::numeric_limits<double>::infinity();
  // Worst case over the error: d_e = d_min. With a the cosine between u and e, the mass power
  // 1/2 p_m |u|^3 a (2 - a^2) must stay below d_min a^2 |u|^2 + d (1 - a^2) |u|^2.
  const double d_min = params.d_min;
  const double d = params.d;
  const auto bound_at = [&](double a) {
    return 2.0 * (d_min * a * a + d * (1.0 - a * a)) / (params.p_m * a * (2.0 - a * a));
  };
  // Stationary points: with c = d_min - d <= 0 and z = a^2, c z^2 + (2c + 3d) z - 2d = 0.
  double best = bound_at(1.0);
  const double c = d_min - d;
  const double b = 2.0 * c + 3.0 * d;
  double roots[2] = {-1.0, -1.0};
  if (c == 0.0) {
    roots[0] = 2.0 / 3.0;
  } else {
    const double discriminant = b * b + 8.0 * c * d;
    if (discriminant >= 0.0) {
      const double sq = std::sqrt(discriminant);
      roots[0] = (-b + sq) / (2.0 * c);
      roots[1] = (-b - sq) / (2.0 * c);
    }
  }
  for (const double z : roots) {
    if (z > 0.0 && z < 1.0) best = std::min(best, bound_at(std::sqrt(z)));
  }
  return best;
}

}  // namespace dlomimic
