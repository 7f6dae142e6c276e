#include "dlomimic/control/haptic_primitive.hpp"

#include <chrono>
#include <cmath>

#include "validate.hpp"

namespace dlomimic {

void SettleParams::validate(const char* owner) const {
  const std::string o(owner);
  require::positive(o + ".gain", gain, " N/(m s)");
  require::positive(o + ".max_force", max_force, " N");
  require::positive(o + ".tolerance", tolerance, " m");
  require::positive(o + ".duration", duration, " s");
}

HapticPrimitive::HapticPrimitive(Trajectory trajectory, const AdmittanceParams& params,
                                 const TimeWarp& time_warp, std::size_t log_capacity,
                                 const SettleParams& settle)
    : trajectory_(std::move(trajectory)), admittance_(params), time_warp_(time_warp), settle_(settle) {
  settle_.validate("SettleParams");
  if (log_capacity == 0) {
    log_capacity = static_cast<std::size_t>(
                       std::ceil(trajectory_.last_index() / time_warp_.delta_tau_min())) + 1;
    // + 1: the phase's time, a sum of dt, can reach duration one step late.
    if (settle_.enabled) log_capacity += static_cast<std::size_t>(std::ceil(settle_.duration / trajectory_.dt())) + 1;
  }
  log_.resize(static_cast<Eigen::Index>(log_capacity), kLogColumns);
  log_.setZero();
  reset(trajectory_.poses().row(0).transpose());
}

Status HapticPrimitive::reset(const Vector7& pose, const Vector6& twist) {
  const Status status = admittance_.reset(pose, twist);
  if (status != Status::Ok) {
    fault_ = admittance_.fault();
    return status;
  }
  time_warp_.reset();
  log_size_ = 0;
  log_dropped_ = 0;
  time_ = 0.0;
  settle_force_.setZero();
  settle_time_ = 0.0;
  settled_ = false;
  sample_reference(0.0, pose_d_, wrench_d_);
  fault_ = "";
  return Status::Ok;
}

Status HapticPrimitive::set_reference_offset(const Vector3& offset) {
  if (!offset.allFinite()) return Status::InvalidInput;
  reference_offset_ = offset;
  return Status::Ok;
}

void HapticPrimitive::sample_reference(double tau, Vector7& pose_d, Vector6& wrench_d) const {
  trajectory_.sample(tau, pose_d, wrench_d);
  pose_d.head<3>() += reference_offset_;
}

Status HapticPrimitive::step(const Vector6& wrench, double dt, Vector7& pose_cmd) {
  if (!wrench.allFinite()) {
    fault_ = "wrench";
    pose_cmd = admittance_.pose();
    return Status::InvalidInput;
  }
  if (!std::isfinite(dt) || dt <= 0.0) {
    fault_ = "dt";
    pose_cmd = admittance_.pose();
    return Status::InvalidInput;
  }
  const bool at_end = finished();
  Vector7 pose_d;
  Vector6 wrench_d;
  sample_reference(time_warp_.tau(), pose_d, wrench_d);  // tau is finite by construction
  const bool settling = settle_.enabled && reference_done() && !settled_;
  if (settling) {
    // b' = gain e with the error of the last step (the admittance's, at its start), |b| bounded.
    settle_force_ += dt * settle_.gain * admittance_.error().head<3>();
    const double norm = settle_force_.norm();
    if (norm > settle_.max_force) settle_force_ *= settle_.max_force / norm;
  }
  wrench_d.head<3>() += settle_force_;  // zero unless settling or settled
  const Status status = admittance_.step(pose_d, wrench_d, wrench, dt, pose_cmd);
  if (status != Status::Ok) {
    fault_ = admittance_.fault();
    return status;
  }
  fault_ = "";
  pose_d_ = pose_d;
  wrench_d_ = wrench_d;
  time_ += dt;
  const AdaptedGains& gains = admittance_.gains();
  // eq. (4) per cycle of the trajectory's period; scaled when the control period differs.
  time_warp_.advance(gains.e_norm, dt / trajectory_.dt());
  if (settling) {
    settle_time_ += dt;
    settled_ = gains.e_norm < settle_.tolerance || settle_time_ >= settle_.duration;
  }
  if (log_size_ < static_cast<std::size_t>(log_.rows())) {
    auto row = log_.row(static_cast<Eigen::Index>(log_size_++));
    row[kTime] = time_;
    row[kTau] = time_warp_.tau();
    row.segment<3>(kEx) = admittance_.error().head<3>().transpose();
    row[kENorm] = gains.e_norm;
    row[kMe] = gains.m_e;
    row[kDe] = gains.d_e;
    row[kKe] = gains.k_e;
    const EnergyAccount& energy = admittance_.energy();
    row[kStorage] = energy.storage;
    row[kPowerPort] = energy.power_port;
    row[kPowerReference] = energy.power_reference;
    row[kPowerDissipated] = energy.power_dissipated;
    row[kPowerGain] = energy.power_gain;
    row[kPowerNumerical] = energy.power_numerical;
    row[kTank] = energy.tank;
  } else {
    ++log_dropped_;
  }
  return at_end ? Status::Finished : Status::Ok;
}

std::int64_t time_haptic_primitive_steps(HapticPrimitive& primitive, const Vector6& wrench,
                                         double dt, std::int64_t n) {
  Vector7 pose_cmd;
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t i = 0; i < n; ++i) primitive.step(wrench, dt, pose_cmd);
  const auto stop = std::chrono::steady_clock::now();
  return std::chrono::duration_cast<std::chrono::nanoseconds>(stop - start).count();
}

}  // namespace dlomimic
