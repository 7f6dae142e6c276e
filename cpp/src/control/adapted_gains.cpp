#include "dlomimic/control/adapted_gains.hpp"

#include <algorithm>

namespace dlomimic {

AdaptedGains adapted_gains(const AdmittanceParams& params, const Vector3& e) {
  AdaptedGains gains;
  gains.e_norm = e.norm();
  // Footnote of eq. (2): for e = 0 the paper takes R = I; the direction then does not matter,
  // since every gain along e equals its basic value at |e| = 0 (k_min <= k, d_min <= d).
  gains.direction = gains.e_norm > 0.0 ? Vector3(e / gains.e_norm) : Vector3::UnitX();
  gains.m = params.m;
  gains.d = params.d;
  gains.k = params.k;
  gains.m_e = params.m + params.p_m * gains.e_norm;
  gains.d_e = std::max(params.d_min, params.d - params.p_d * gains.e_norm);
  gains.k_e = std::max(params.k_min, params.k - params.p_k * gains.e_norm);
  return gains;
}

}  // namespace dlomimic
