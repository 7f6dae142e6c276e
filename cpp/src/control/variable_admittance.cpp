#include "dlomimic/control/variable_admittance.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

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
  mass_ = gains_.M();
  first_step_ = true;
  tank_ = params_.passivity == PassivityMode::Tank ? params_.tank_initial
                                                   : std::numeric_limits<double>::quiet_NaN();
  storage_ = 0.0;
  potential_end_ = 0.0;
  energy_ = EnergyAccount();
  energy_.tank = tank_;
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

  const AdaptedGains& g = gains_;
  const Vector3& M_o = params_.M_o;
  const Vector3& D_o = params_.D_o;
  const Vector3& K_o = params_.K_o;

  // Energy before the step: the potential at this step's error, and the switch of the rendered
  // mass from the previous step's to M(e) at the current velocity.
  const double potential_translation = stiffness_potential(params_, g.e_norm);
  const double potential = potential_translation + 0.5 * e_r.dot(K_o.cwiseProduct(e_r));
  const Matrix3 mass_target = g.M();
  double energy_reference = 0.0;
  if (first_step_) {
    mass_ = mass_target;  // S(0) is defined with the first step's mass: no switch to pay
    storage_ = 0.5 * u_.dot(mass_ * u_) + potential + 0.5 * w_.dot(M_o.cwiseProduct(w_));
    first_step_ = false;
  } else {
    energy_reference = potential - potential_end_;
  }
  const double energy_switch = 0.5 * u_.dot((mass_target - mass_) * u_);
  double paid = 1.0;  // share of the switch that is applied
  if (params_.passivity == PassivityMode::Tank && energy_switch > 0.0 &&
      tank_ - energy_switch < params_.tank_min) {
    paid = std::max(0.0, tank_ - params_.tank_min) / energy_switch;
  }
  if (params_.passivity == PassivityMode::Tank) {
    tank_ = paid < 1.0 ? params_.tank_min : tank_ - energy_switch;  // exact floor when withheld
  }

  // Translation: u+ = (M + dt D + dt^2 K)^-1 (M u + dt (e_f - K e)); every matrix is
  // across I + (along - across) r r^T, so the inverse is 1/across I + (1/along - 1/across) r r^T.
  const Vector3 u_before = u_;
  if (paid == 1.0) {
    mass_ = mass_target;
    const Vector3 rhs = g.apply(g.m, g.m_e, u_) + dt * (e_f.head<3>() - g.k_e * e);  // K e = k_e e
    const double a_across = g.m + dt * g.d + dt * dt * g.k;
    const double a_along = g.m_e + dt * g.d_e + dt * dt * g.k_e;
    u_ = g.apply(1.0 / a_across, 1.0 / a_along, rhs);
  } else {
    // Withheld switch: M is between the previous mass and M(e), no longer in the eigenbasis of e.
    mass_ += paid * (mass_target - mass_);
    const Matrix3 A = mass_ + dt * g.D() + dt * dt * g.K();
    u_ = A.llt().solve(mass_ * u_ + dt * (e_f.head<3>() - g.k_e * e));
  }
  const Vector3 v = u_ + v_d;
  position_ += dt * v;

  // Rotation: the same per axis with the constant diagonal gains.
  const Vector3 w_before = w_;
  w_ = (M_o.cwiseProduct(w_) + dt * (e_f.tail<3>() - K_o.cwiseProduct(e_r)))
           .cwiseQuotient(M_o + dt * D_o + dt * dt * K_o);
  const Vector3 w = w_ + w_d;
  orientation_ = (exp_so3(dt * w) * orientation_).normalized();

  // Energy after the step. The error at the end of the step is taken against the reference
  // extrapolated over the step (held in the paper form, moving on at v_d, w_d in the tracking
  // form); what the next reference differs from it is the next step's power_reference.
  const Vector3 e_end = e + dt * u_;  // = position_ - extrapolated reference
  const double potential_translation_end = stiffness_potential(params_, e_end.norm());
  const Quaternion orientation_d_end =
      params_.form == AdmittanceForm::Tracking ? Quaternion(exp_so3(dt * w_d) * orientation_d)
                                               : orientation_d;
  const Vector3 e_r_end = orientation_error(orientation_, orientation_d_end);
  const double potential_rotation_end = 0.5 * e_r_end.dot(K_o.cwiseProduct(e_r_end));
  potential_end_ = potential_translation_end + potential_rotation_end;
  const double storage_end = 0.5 * u_.dot(mass_ * u_) + 0.5 * w_.dot(M_o.cwiseProduct(w_)) +
                             potential_end_;
  // Numerical dissipation of the linearly implicit Euler (docs/control.md): the kinetic term
  // 1/2 du^T M du, and what the frozen K(e) applied to e_end stores less than V does; for the
  // rotation 1/2 dw^T M_o dw + 1/2 de^T K_o de less the exp map's second-order error.
  const Vector3 du = u_ - u_before;
  const Vector3 de = dt * u_;
  const double numerical_translation =
      0.5 * du.dot(mass_ * du) -
      (potential_translation_end - potential_translation - de.dot(g.apply(g.k, g.k_e, e_end)));
  const Vector3 dw = w_ - w_before;
  const Vector3 de_r = dt * w_;
  const Vector3 e_r_linear = e_r + de_r;
  const double numerical_rotation =
      0.5 * dw.dot(M_o.cwiseProduct(dw)) + 0.5 * de_r.dot(K_o.cwiseProduct(de_r)) -
      (potential_rotation_end - 0.5 * e_r_linear.dot(K_o.cwiseProduct(e_r_linear)));
  energy_.storage_previous = storage_;
  energy_.storage = storage_end;
  energy_.power_port = e_f.head<3>().dot(u_) + e_f.tail<3>().dot(w_);
  energy_.power_reference = energy_reference / dt;
  energy_.power_dissipated = g.apply(g.d, g.d_e, u_).dot(u_) + w_.dot(D_o.cwiseProduct(w_));
  energy_.power_gain = paid * energy_switch / dt;
  energy_.power_numerical = (numerical_translation + numerical_rotation) / dt;
  energy_.withheld = (1.0 - paid) * energy_switch;
  if (params_.passivity == PassivityMode::Tank) {
    tank_ = std::min(params_.tank_max, tank_ + params_.tank_share * dt * energy_.power_dissipated);
  }
  energy_.tank = tank_;
  storage_ = storage_end;

  previous_position_d_ = position_d;
  previous_orientation_d_ = orientation_d;
  has_previous_reference_ = true;
  twist_ << v, w;
  pose_cmd_ << position_, orientation_.w(), orientation_.x(), orientation_.y(), orientation_.z();
  pose_cmd = pose_cmd_;
  return Status::Ok;
}

}  // namespace dlomimic
