#include "dlomimic/teleop/bilateral_coupling.hpp"

#include <cmath>
#include <string>

#include "dlomimic/math/so3.hpp"
#include "validate.hpp"

namespace dlomimic {
void BilateralCouplingParams::validate() const {
  require::positive("BilateralCouplingParams.mass", mass);
  require::positive("BilateralCouplingParams.damping", damping);
  require::positive("BilateralCouplingParams.inertia", inertia);
  require::positive("BilateralCouplingParams.rotational_damping", rotational_damping);
  require::positive("BilateralCouplingParams.slave_mass", slave_mass);
  require::positive("BilateralCouplingParams.slave_damping", slave_damping);
  require::positive("BilateralCouplingParams.slave_stiffness", slave_stiffness);
  require::positive("BilateralCouplingParams.slave_inertia", slave_inertia);
  require::positive("BilateralCouplingParams.slave_rotational_damping", slave_rotational_damping);
  require::positive("BilateralCouplingParams.slave_rotational_stiffness", slave_rotational_stiffness);
}

BilateralCoupling::BilateralCoupling(const BilateralCouplingParams& params) : params_(params) {
  params_.validate();
  Vector7 identity;
  identity << 0, 0, 0, 1, 0, 0, 0;
  reset(identity);
}

Status BilateralCoupling::reset(const Vector7& pose) {
  if (!pose.allFinite() || pose.tail<4>().norm() < 1e-9) {
    fault_ = "pose";
    return Status::InvalidInput;
  }
  position_ = pose.head<3>();
  orientation_ = Quaternion(pose[3], pose[4], pose[5], pose[6]).normalized();
  v_.setZero();
  w_.setZero();
  e_.setZero();
  ed_.setZero();
  er_.setZero();
  erd_.setZero();
  state_.feedback.setZero();
  fault_ = "";
  publish();
  return Status::Ok;
}

Status BilateralCoupling::step(const Vector6& f_master, const Vector6& f_slave, double dt) {
  const char* bad = nullptr;
  if (!f_master.allFinite()) bad = "f_master";
  else if (!f_slave.allFinite()) bad = "f_slave";
  else if (!std::isfinite(dt) || dt <= 0.0) bad = "dt";
  if (bad != nullptr) {
    fault_ = bad;
    return Status::InvalidInput;
  }
  fault_ = "";
  const BilateralCouplingParams& p = params_;

  // Virtual admittance: both forces on one mass-damper (implicit Euler).
  const Vector6 f = f_master + f_slave;
  const Vector3 v_new = (p.mass * v_ + dt * f.head<3>()) / (p.mass + dt * p.damping);
  const Vector3 w_new =
      (p.inertia * w_ + dt * f.tail<3>()) / (p.inertia + dt * p.rotational_damping);
  // Feedback on the hand: the device holds the handle on x_v, so it pushes back on the hand with
  // f_slave - (M_v a_v + D_v v_v) (= -f_master): the contact force plus the virtual dynamics.
  const Vector3 inertial = p.mass * (v_new - v_) / dt + p.damping * v_new;
  const Vector3 inertial_r = p.inertia * (w_new - w_) / dt + p.rotational_damping * w_new;
  state_.feedback.head<3>() = f_slave.head<3>() - inertial;
  state_.feedback.tail<3>() = f_slave.tail<3>() - inertial_r;
  v_ = v_new;
  w_ = w_new;
  position_ += dt * v_;
  orientation_ = (exp_so3(dt * w_) * orientation_).normalized();

  // Slave impedance M_s e'' + D_s e' + K_s e = f_slave (implicit Euler).
  ed_ = (p.slave_mass * ed_ + dt * (f_slave.head<3>() - p.slave_stiffness * e_)) /
        (p.slave_mass + dt * p.slave_damping + dt * dt * p.slave_stiffness);
  e_ += dt * ed_;
  erd_ = (p.slave_inertia * erd_ + dt * (f_slave.tail<3>() - p.slave_rotational_stiffness * er_)) /
         (p.slave_inertia + dt * p.slave_rotational_damping +
          dt * dt * p.slave_rotational_stiffness);
  er_ += dt * erd_;
  publish();
  return Status::Ok;
}

void BilateralCoupling::publish() {
  state_.master_pose << position_, orientation_.w(), orientation_.x(), orientation_.y(),
      orientation_.z();
  state_.master_twist << v_, w_;
  const Quaternion q_slave = (exp_so3(er_) * orientation_).normalized();
  state_.slave_command << position_ + e_, q_slave.w(), q_slave.x(), q_slave.y(), q_slave.z();
  state_.slave_offset << e_, er_;
}

}  // namespace dlomimic
