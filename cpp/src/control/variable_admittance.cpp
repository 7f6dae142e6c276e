#include "dlomimic/control/variable_admittance.hpp"

#include <cmath>

#include "dlomimic/math/so3.hpp"

namespace dlomimic {
namespace {

bool quaternion_usable(const Vector7& pose) { return pose.tail<4>().norm() > 1e-9; }

Quaternion quaternion_of(const Vector7& pose) {
  return Quaternion(pose[3], pose[4], pose[5], pose[6]).normalized();
}

}  // namespace

VariableAdmittance::VariableAdmittance(const AdmittanceParams& params) : params_(params) {
  params_.validate();
  Vector7 identity;
  identity << 0, 0, 0, 1, 0, 0, 0;
  reset(identity);
}

Status VariableAdmittance::reset(const Vector7& pose, const Vector6& twist) {
  if (!pose.allFinite() || !quaternion_usable(pose)) {
    fault_ = "pose";
    return Status::InvalidInput;
  }
  if (!twist.allFinite()) {
    fault_ = "twist";
    return Status::InvalidInput;
  }
  position_ = pose.head<3>();
  orientation_ = quaternion_of(pose);
  // The reference is at rest until a second pose_d arrives, so in both forms u = twist.
  u_ = twist.head<3>();
  w_ = twist.tail<3>();
  twist_ = twist;
  has_previous_reference_ = false;
  error_.setZero();
  gains_ = adapted_gains(params_, Vector3::Zero());
  pose_cmd_ << position_, orientation_.w(), orientation_.x(), orientation_.y(), orientation_.z();
  fault_ = "";
  return Status::Ok;
}

Status VariableAdmittance::step(const Vector7& pose_d, const Vector6& wrench_d,
                                const Vector6& wrench, double dt, Vector7& pose_cmd) {
  const char* bad = nullptr;
  if (!pose_d.allFinite() || !quaternion_usable(pose_d)) bad = "pose_d";
  else if (!wrench_d.allFinite()) bad = "wrench_d";
  else if (!wrench.allFinite()) bad = "wrench";
  else if (!std::isfinite(dt) || dt <= 0.0) bad = "dt";
  if (bad != nullptr) {
    fault_ = bad;
    pose_cmd = pose_cmd_;
    return Status::InvalidInput;
  }
  fault_ = "";
  const Vector3 position_d = pose_d.head<3>();
  const Quaternion orientation_d = quaternion_of(pose_d);

  // Errors and gains at the start of the step.
  const Vector3 e = position_ - position_d;
  const Vector3 e_r = orientation_error(orientation_, orientation_d);
  error_ << e, e_r;
  gains_ = adapted_gains(params_, e);
  const Vector6 e_f = wrench - wrench_d;

  // Reference twist (tracking form only): finite difference of successive references.
  Vector3 v_d = Vector3::Zero();
  Vector3 w_d = Vector3::Zero();
  if (params_.form == AdmittanceForm::Tracking && has_previous_reference_) {
    v_d = (position_d - previous_position_d_) / dt;
    w_d = log_so3(orientation_d * previous_orientation_d_.conjugate()) / dt;
  }

  // Translation: u+ = (M + dt D + dt^2 K)^-1 (M u + dt (e_f - K e)); every matrix is
  // across I + (along - across) r r^T, so the inverse is 1/across I + (1/along - 1/across) r r^T.
  const AdaptedGains& g = gains_;
  const Vector3 rhs = g.apply(g.m, g.m_e, u_) + dt * (e_f.head<3>() - g.k_e * e);  // K e = k_e e
  const double a_across = g.m + dt * g.d + dt * dt * g.k;
  const double a_along = g.m_e + dt * g.d_e + dt * dt * g.k_e;
  u_ = g.apply(1.0 / a_across, 1.0 / a_along, rhs);
  const Vector3 v = u_ + v_d;
  position_ += dt * v;

  // Rotation: the same per axis with the constant diagonal gains.
  const Vector3& M_o = params_.M_o;
  const Vector3& D_o = params_.D_o;
  const Vector3& K_o = params_.K_o;
  w_ = (M_o.cwiseProduct(w_) + dt * (e_f.tail<3>() - K_o.cwiseProduct(e_r)))
           .cwiseQuotient(M_o + dt * D_o + dt * dt * K_o);
  const Vector3 w = w_ + w_d;
  orientation_ = (exp_so3(dt * w) * orientation_).normalized();

  previous_position_d_ = position_d;
  previous_orientation_d_ = orientation_d;
  has_previous_reference_ = true;
  twist_ << v, w;
  pose_cmd_ << position_, orientation_.w(), orientation_.x(), orientation_.y(), orientation_.z();
  pose_cmd = pose_cmd_;
  return Status::Ok;
}

}  // namespace dlomimic
