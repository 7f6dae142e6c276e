#pragma once
// The haptic control primitive of Sec. III-A: a demonstrated chunk P_i tracked by the variable
// admittance (eq. 1) with the time-warped index tau (eq. 4). One step() per control period:
// sample the reference at tau, step the admittance, advance tau by |e|, log.
//
// The settle phase (beyond the paper; SettleParams::enabled = false is the paper's primitive,
// bit-identical): once tau has reached the last sample, the primitive holds the final set-point
// and integrates the remaining translational error into the wrench reference,
//
//     b' = gain * e,   |b| <= max_force,   wrench_d(final) + (b, 0)   in eq. (1)'s e_f,
//
// until |e| < tolerance or `duration` has passed; b is then kept (frozen). e is the admittance's
// error, its pose against the final (registered) set-point. Why: at rest eq. (1) is K e = e_f, so
// a contact that needs the force F more than the demonstration showed (a stickier tube, a tighter
// clip) leaves the hand F / K short of the demonstrated end pose (7.7 N / 378 N/m = 20 mm at
// friction 1.2, docs/results.md), and the insertion stops there. With b the rest is
// K e = e_f - b: the hand comes within `tolerance` of the end pose whenever the extra force is at
// most max_force, and pushes with max_force more than demonstrated otherwise. Against the
// admittance's own first-order response (D e' + K e = -b) the loop is D s^2 + K s + gain = 0:
// critically damped at gain = K^2 / (4 D) (67 N/(m s) at k = 400 N/m, d = 600 Ns/m); the default
// 100 is a little above it, underdamped (zeta = K / (2 sqrt(gain D)) = 0.82). Known risk: if the
// resistance vanishes after the phase (the tube snaps in), the kept b moves the hand up to b / K
// past the set-point (at most 50 mm at 20 N, 400 N/m) until the primitive is left.
#include <cstddef>
#include <cstdint>

#include "dlomimic/control/time_warp.hpp"
#include "dlomimic/control/trajectory.hpp"
#include "dlomimic/control/variable_admittance.hpp"

namespace dlomimic {

//! The settle phase at the end of a haptic primitive (see above). Off by default.
struct SettleParams {
  bool enabled = false;     //!< settle (false: the paper's primitive, bit-identical)
  double gain = 100.0;      //!< b' per metre of error [N/(m s)]
  double max_force = 20.0;  //!< bound on |b| [N]
  double tolerance = 0.005; //!< settled once |e| is below [m]
  double duration = 10.0;   //!< at most this long after the reference's end [s]

  //! ParameterError naming the field and value unless gain, max_force, tolerance and duration are
  //! finite and > 0. `owner` prefixes the field ("TaskRunnerParams.settle").
  void validate(const char* owner) const;
};

class HapticPrimitive {
 public:
  //! Log columns, one row per step; the energy columns are the admittance's EnergyAccount
  //! (storage [J], powers [W], tank [J], NaN when passivity is off).
  enum LogColumn {
    kTime = 0, kTau, kEx, kEy, kEz, kENorm, kMe, kDe, kKe,
    kStorage, kPowerPort, kPowerReference, kPowerDissipated, kPowerGain, kPowerNumerical, kTank,
    kLogColumns
  };

  //! Copies its inputs, allocates the log (log_capacity rows; 0 = the most steps the reference
  //! can take at the trajectory's own period: ceil((T-1)/delta_tau_min) + 1, plus the settle
  //! phase's duration at that period when it is enabled) and resets to the first pose of the
  //! trajectory. Throws ParameterError for invalid params.
  HapticPrimitive(Trajectory trajectory, const AdmittanceParams& params, const TimeWarp& time_warp,
                  std::size_t log_capacity = 0, const SettleParams& settle = SettleParams());

  //! Admittance to pose at twist (see VariableAdmittance::reset), tau = 0, log cleared. Keeps the
  //! reference offset.
  Status reset(const Vector7& pose, const Vector6& twist = Vector6::Zero());

  //! Moves every reference position by `offset` (base frame) [m] from the next step (reset()
  //! keeps it): the reference registration of TaskRunnerParams::register_references. Orientations
  //! and wrenches are unchanged. InvalidInput (nothing changed) if it is not finite.
  Status set_reference_offset(const Vector3& offset);
  const Vector3& reference_offset() const { return reference_offset_; }
  //! The reference at tau [samples], moved by the reference offset.
  void sample_reference(double tau, Vector7& pose_d, Vector6& wrench_d) const;

  //! One control period dt [s] with the measured external wrench [N, Nm] (base frame). Writes the
  //! pose command. Returns Ok, Finished (the primitive was finished() before this step: the
  //! admittance keeps holding the final set-point compliantly) or InvalidInput (nothing changed,
  //! pose_cmd = last command). Never allocates: once the log is full further steps are counted in
  //! log_dropped() instead of logged.
  Status step(const Vector6& wrench, double dt, Vector7& pose_cmd);

  double tau() const { return time_warp_.tau(); }  //!< [samples]
  //! True once tau has reached the last sample of the reference.
  bool reference_done() const { return time_warp_.tau() >= trajectory_.last_index(); }
  //! True once the reference is done and, with the settle phase, the phase has ended.
  bool finished() const { return reference_done() && (!settle_.enabled || settled_); }
  //! The settle phase's wrench offset b [N] (base frame; zero before the phase).
  const Vector3& settle_force() const { return settle_force_; }
  double settle_time() const { return settle_time_; }  //!< time spent settling [s]
  const SettleParams& settle() const { return settle_; }
  double time() const { return time_; }  //!< time since reset [s]
  const Vector7& pose_d() const { return pose_d_; }      //!< reference of the last step
  const Vector6& wrench_d() const { return wrench_d_; }  //!< reference of the last step
  const Vector7& pose() const { return admittance_.pose(); }  //!< current command
  const VariableAdmittance& admittance() const { return admittance_; }
  const TimeWarp& time_warp() const { return time_warp_; }
  const Trajectory& trajectory() const { return trajectory_; }
  //! (capacity, kLogColumns); rows [0, log_size()) are valid.
  const Eigen::Matrix<double, Eigen::Dynamic, kLogColumns, Eigen::RowMajor>& log() const {
    return log_;
  }
  std::size_t log_size() const { return log_size_; }
  std::size_t log_dropped() const { return log_dropped_; }
  const char* fault() const { return fault_; }

 private:
  Trajectory trajectory_;
  VariableAdmittance admittance_;
  TimeWarp time_warp_;
  SettleParams settle_;
  Vector3 settle_force_ = Vector3::Zero();
  double settle_time_ = 0.0;
  bool settled_ = false;
  Eigen::Matrix<double, Eigen::Dynamic, kLogColumns, Eigen::RowMajor> log_;
  std::size_t log_size_ = 0;
  std::size_t log_dropped_ = 0;
  double time_ = 0.0;
  Vector7 pose_d_ = Vector7::Zero();
  Vector6 wrench_d_ = Vector6::Zero();
  Vector3 reference_offset_ = Vector3::Zero();
  const char* fault_ = "";
};

//! Runs n steps of primitive with a constant wrench and period dt; returns the elapsed wall time
//! [ns] (steady clock). For `dlomimic bench core`; the primitive's state advances.
std::int64_t time_haptic_primitive_steps(HapticPrimitive& primitive, const Vector6& wrench,
                                         double dt, std::int64_t n);

}  // namespace dlomimic
