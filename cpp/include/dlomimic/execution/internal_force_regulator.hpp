#pragma once
// Internal-force regulation of a Support (beyond the paper: large safety stops came from the two
// arms fighting over the tube). While both hands hold the tube, the supporting arm (the
// position-controlled holder; the other hand carries the tube in its Grasp, or releases it while the
// Support presents it) yields along the line between the hands so that the internal force f_int
// (force_stats.hpp: + the hands pull the tube apart, - they push it together) stays inside the band
// [lower, upper]. An offset d [m] towards the other hand is added to the Support's commanded
// position, integrated from the force beyond the band:
//
//     d' = gain * (f_int - clamp(f_int, lower, upper)),   |d'| <= max_speed,   |d| <= max_offset
//
// d > 0 moves the supporting hand towards the other one (less tension), d < 0 away (less
// compression). Inside the band d' = 0 and d is KEPT (documented choice): decaying it back would
// pull the hand back until f_int sits on the band's edge, so the tube would always be loaded with
// the edge force instead of resting anywhere inside; kept, the supporting hand stays where the tube
// put it. The offset is dropped when the next Support starts: every primitive starts from the
// measured pose, which already holds it.
//
// Stability: the dead band keeps the F/T noise inside the band out of the integrator. Beyond the
// band, against a tube (and arm) of axial stiffness k the error decays as exp(-gain k t): the
// discrete loop is monotone for dt gain k < 1 (k < 200 000 N/m at the default gain and 1 kHz), and
// with a first-order lag T of the arm's position response the loop's damping ratio is
// 1 / (2 sqrt(T gain k)) (0.7 at the default gain for k = 5000 N/m, T = 20 ms). A carry that
// stretches the tube at v [m/s] along the line is followed with the force v / gain beyond the band
// (2 N at 1 cm/s) up to max_speed.
//
// step() never allocates and never throws.
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

//! TaskRunnerParams::internal_force_band: the band and the admittance of the supporting arm along
//! the line between the hands. Off by default (the paper's position-controlled Support).
struct InternalForceBand {
  bool enabled = false;     //!< regulate (false: the paper's Support, bit-identical)
  double lower = -10.0;     //!< f_lo [N] (negative: compression)
  double upper = 10.0;      //!< f_hi [N] (positive: tension)
  double gain = 0.005;      //!< compliance along the line, d' per newton beyond the band [m/(N s)]
  double max_offset = 0.10; //!< bound on |d| [m]
  double max_speed = 0.10;  //!< bound on |d'| [m/s]

  //! ParameterError naming the field and value unless lower <= upper (finite), gain, max_offset,
  //! max_speed finite and > 0. `owner` prefixes the field ("TaskRunnerParams.internal_force_band").
  void validate(const char* owner) const;
};

class InternalForceRegulator {
 public:
  explicit InternalForceRegulator(const InternalForceBand& band = InternalForceBand());
  //! d = 0 (a new Support starts from the measured pose). The peak is kept.
  void reset() { offset_ = 0.0; }
  //! One control period dt [s] with the measured f_int [N]; NaN (the hands are not both holding the
  //! tube) or dt <= 0 keeps d. Returns d [m].
  double step(double internal_force, double dt);
  //! The offset d [m] as a displacement of the `yielding` hand towards the `other` one (base frame,
  //! measured positions); zero when the hands are less than 1 mm apart.
  Vector3 displacement(const ArmState& yielding, const ArmState& other) const;

  double offset() const { return offset_; }            //!< d [m]
  double peak_offset() const { return peak_offset_; }  //!< largest |d| since construction [m]
  const InternalForceBand& band() const { return band_; }

 private:
  InternalForceBand band_;
  double offset_ = 0.0;
  double peak_offset_ = 0.0;
};

}  // namespace dlomimic
