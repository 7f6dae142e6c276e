#pragma once
// Error-dependent time warping of eq. (4): tau(t) = tau(t-1) + max(dtau_min, dtau - p_tau |e(t)|),
// tau(0) = 0. Index units: one unit = one sample of the demonstrated trajectory.
#include "dlomimic/control/paper_constants.hpp"
#include "dlomimic/error.hpp"

namespace dlomimic {

class TimeWarp {
 public:
  //! Throws ParameterError unless 0 < delta_tau_min <= delta_tau and p_tau >= 0 (all finite).
  explicit TimeWarp(double delta_tau = paper::kDeltaTau, double delta_tau_min = paper::kDeltaTauMin,
                    double p_tau = paper::kPTau);

  //! One cycle of eq. (4) for the translational error norm e_norm [m]. cycles scales the
  //! increment for a control period different from the trajectory's sample period
  //! (cycles = dt / trajectory dt; 1 = eq. (4) exactly). InvalidInput (tau unchanged) if e_norm
  //! or cycles is negative or not finite.
  Status advance(double e_norm, double cycles = 1.0);
  //! The increment eq. (4) adds for e_norm [samples].
  double increment(double e_norm) const;
  //! tau = 0.
  void reset() { tau_ = 0.0; }
  //! Current index [samples].
  double tau() const { return tau_; }

  double delta_tau() const { return delta_tau_; }          //!< [samples/cycle]
  double delta_tau_min() const { return delta_tau_min_; }  //!< [samples/cycle]
  double p_tau() const { return p_tau_; }                  //!< [samples/(cycle m)]

 private:
  double delta_tau_;
  double delta_tau_min_;
  double p_tau_;
  double tau_ = 0.0;
};

}  // namespace dlomimic
