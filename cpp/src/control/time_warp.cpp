#include "dlomimic/control/time_warp.hpp"

#include <algorithm>
#include <cmath>

#include "validate.hpp"

namespace dlomimic {
TimeWarp::TimeWarp(double delta_tau, double delta_tau_min, double p_tau)
    : delta_tau_(delta_tau), delta_tau_min_(delta_tau_min), p_tau_(p_tau) {
  if (!std::isfinite(delta_tau) || delta_tau <= 0.0) require::fail("TimeWarp.delta_tau", "> 0", delta_tau);
  // delta_tau_min > 0: with 0 a large error would stop the reference for good.
  if (!std::isfinite(delta_tau_min) || delta_tau_min <= 0.0 || delta_tau_min > delta_tau) {
    require::fail("TimeWarp.delta_tau_min", "in (0, delta_tau]", delta_tau_min);
  }
  if (!std::isfinite(p_tau) || p_tau < 0.0) require::fail("TimeWarp.p_tau", ">= 0", p_tau);
}

double TimeWarp::increment(double e_norm) const {
  return std::max(delta_tau_min_, delta_tau_ - p_tau_ * e_norm);
}

Status TimeWarp::advance(double e_norm, double cycles) {
  if (!std::isfinite(e_norm) || e_norm < 0.0 || !std::isfinite(cycles) || cycles < 0.0) {
    return Status::InvalidInput;
  }
  tau_ += cycles * increment(e_norm);
  return Status::Ok;
}

}  // namespace dlomimic
