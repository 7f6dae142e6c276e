#include "dlomimic/sim/cartesian_controller.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "dlomimic/math/so3.hpp"

namespace dlomimic::sim {

namespace {

using RowMatrix3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

int require_id(const mjModel* m, int type, const std::string& name, const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw ParameterError("CartesianController: the model has no " + std::string(what) + " '" +
                         name + "'");
  }
  return id;
}

void require(const char* field, double value, bool strictly_positive) {
  const bool ok = std::isfinite(value) && (strictly_positive ? value > 0.0 : value >= 0.0);
  if (!ok) {
    std::ostringstream msg;
    msg << "CartesianControllerParams." << field << " must be finite and "
        << (strictly_positive ? "> 0" : ">= 0") << ", got " << value;
    throw ParameterError(msg.str());
  }
}

}  // namespace

void validate(const CartesianControllerParams& p) {
  validate(p.ik);
  require("tracking_gain [1/s]", p.tracking_gain, false);
  require("max_joint_lead [rad]", p.max_joint_lead, true);
  require("limit_clearance [rad]", p.limit_clearance, false);
}

Pose site_pose_in_body(const mjModel* /*model*/, const mjData* d, int site_id, int body_id) {
  const Eigen::Map<const Vector3> p_site(d->site_xpos + 3 * site_id);
  const Eigen::Map<const RowMatrix3> R_site(d->site_xmat + 9 * site_id);
  const Eigen::Map<const Vector3> p_body(d->xpos + 3 * body_id);
  const Eigen::Map<const RowMatrix3> R_body(d->xmat + 9 * body_id);
  Pose pose;
  pose.position = R_body.transpose() * (p_site - p_body);
  pose.orientation = Quaternion(Matrix3(R_body.transpose() * R_site)).normalized();
  return pose;
}

CartesianController::CartesianController(const mjModel* model, Arm arm,
                                         const CartesianControllerParams& params,
                                         const SafetyLimits& limits)
    : model_(model), arm_(arm), params_(params), limits_(limits) {
  if (model == nullptr) throw ParameterError("CartesianController: model is null");
  validate(params_);
  validate(limits_);
  const std::string prefix = std::string(to_string(arm)) + "/";
  for (int i = 0; i < 7; ++i) {
    const std::string name = prefix + "joint" + std::to_string(i + 1);
    const int j = require_id(model, mjOBJ_JOINT, name, "joint");
    if (model->jnt_type[j] != mjJNT_HINGE) {
      throw ParameterError("CartesianController: joint '" + name + "' must be a hinge joint");
    }
    qpos_adr_[i] = model->jnt_qposadr[j];
    dof_adr_[i] = model->jnt_dofadr[j];
    const double inf = std::numeric_limits<double>::infinity();
    q_lo_[i] = model->jnt_limited[j] ? model->jnt_range[2 * j] : -inf;
    q_hi_[i] = model->jnt_limited[j] ? model->jnt_range[2 * j + 1] : inf;
  }
  site_id_ = require_id(model, mjOBJ_SITE, prefix + "ee", "site");
  base_id_ = require_id(model, mjOBJ_BODY, "base", "body");
  jacp_.assign(3 * static_cast<std::size_t>(model->nv), 0.0);
  jacr_.assign(3 * static_cast<std::size_t>(model->nv), 0.0);
  scratch_ = mj_makeData(model);
  if (scratch_ == nullptr) throw Error("CartesianController: mj_makeData failed");
  mju_copy(scratch_->qpos, model->qpos0, model->nq);
}

CartesianController::~CartesianController() {
  if (scratch_ != nullptr) mj_deleteData(scratch_);
}

CartesianController::CartesianController(CartesianController&& o) noexcept
    : model_(o.model_),
      arm_(o.arm_),
      params_(o.params_),
      limits_(o.limits_),
      qpos_adr_(o.qpos_adr_),
      dof_adr_(o.dof_adr_),
      site_id_(o.site_id_),
      base_id_(o.base_id_),
      q_lo_(o.q_lo_),
      q_hi_(o.q_hi_),
      q_pref_(o.q_pref_),
      posture_set_(o.posture_set_),
      scratch_(o.scratch_),
      jacp_(std::move(o.jacp_)),
      jacr_(std::move(o.jacr_)),
      J_(o.J_),
      q_(o.q_),
      q_target_(o.q_target_),
      measured_(o.measured_),
      commanded_(o.commanded_),
      kinematic_(o.kinematic_),
      limited_(o.limited_),
      ik_(o.ik_) {
  o.scratch_ = nullptr;
}

void CartesianController::target_kinematics(bool with_jacobian) {
  for (int i = 0; i < 7; ++i) scratch_->qpos[qpos_adr_[i]] = q_target_[i];
  mj_kinematics(model_, scratch_);
  kinematic_ = site_pose_in_body(model_, scratch_, site_id_, base_id_);
  if (!with_jacobian) return;
  mj_comPos(model_, scratch_);
  mj_jacSite(model_, scratch_, jacp_.data(), jacr_.data(), site_id_);
  const Eigen::Map<const RowMatrix3> R_base(scratch_->xmat + 9 * base_id_);
  const int nv = model_->nv;
  for (int i = 0; i < 7; ++i) {
    const int c = dof_adr_[i];
    const Vector3 lin(jacp_[c], jacp_[nv + c], jacp_[2 * nv + c]);
    const Vector3 ang(jacr_[c], jacr_[nv + c], jacr_[2 * nv + c]);
    J_.block<3, 1>(0, i) = R_base.transpose() * lin;
    J_.block<3, 1>(3, i) = R_base.transpose() * ang;
  }
}

void CartesianController::set_preferred_posture(const Eigen::Ref<const Vector7d>& q) {
  if (!q.allFinite()) {
    std::ostringstream msg;
    msg << "CartesianController: preferred posture must be finite, got [" << q.transpose() << "]";
    throw ParameterError(msg.str());
  }
  q_pref_ = q;
  posture_set_ = true;
}

void CartesianController::measure(const mjData* d) {
  for (int i = 0; i < 7; ++i) q_[i] = d->qpos[qpos_adr_[i]];
  measured_ = site_pose_in_body(model_, d, site_id_, base_id_);
}

void CartesianController::reset(const mjData* d) {
  measure(d);
  q_target_ = q_;
  kinematic_ = measured_;
  commanded_ = measured_;
  limited_ = LimitedMotion{measured_, Vector3::Zero(), Vector3::Zero()};
  ik_ = DifferentialIkResult();
  if (!posture_set_) q_pref_ = q_;
}

void CartesianController::hold(const mjData* d) {
  measure(d);
  q_target_ = q_;
  kinematic_ = measured_;
  commanded_ = measured_;
  limited_ = LimitedMotion{measured_, Vector3::Zero(), Vector3::Zero()};
  ik_.dq.setZero();
}

Status CartesianController::command_pose(const Eigen::Ref<const Vector7>& pose) {
  if (!pose.allFinite()) return Status::InvalidInput;
  const double n = pose.tail<4>().norm();
  if (std::abs(n - 1.0) > 1e-3) return Status::InvalidInput;
  commanded_.position = pose.head<3>();
  commanded_.orientation = Quaternion(pose[3] / n, pose[4] / n, pose[5] / n, pose[6] / n);
  return Status::Ok;
}

Status CartesianController::update(const mjData* d, double dt) {
  measure(d);
  // 1. Rate-limit the commanded pose.
  const Vector6 feed_forward = limit_motion(limited_, commanded_, limits_, dt);
  // 2. Feed-forward plus correction of the kinematic error, saturated to the speed limits.
  target_kinematics(true);
  Vector6 error;
  error << limited_.pose.position - kinematic_.position,
      orientation_error(limited_.pose.orientation, kinematic_.orientation);
  Vector6 dx = feed_forward + std::min(1.0, params_.tracking_gain * dt) * error;
  saturate_twist(dx, limits_.linear_speed * dt, limits_.angular_speed * dt);
  // 3. Damped least squares at the joint targets.
  const Vector7d max_step = limits_.joint_velocity * dt;
  ik_ = differential_ik_step(params_.ik, J_, dx, q_target_, q_pref_, q_lo_, q_hi_, max_step, dt);
  // 4. Integrate, then clamp to the anti-windup lead, the joint limits and the joint step limit.
  for (int i = 0; i < 7; ++i) {
    double t = q_target_[i] + ik_.dq[i];
    t = std::min(std::max(t, q_[i] - params_.max_joint_lead), q_[i] + params_.max_joint_lead);
    t = std::min(std::max(t, q_lo_[i] + params_.limit_clearance), q_hi_[i] - params_.limit_clearance);
    // The clamps above may only slow the commanded joint motion, never speed it up.
    t = std::min(std::max(t, q_target_[i] - max_step[i]), q_target_[i] + max_step[i]);
    q_target_[i] = t;
  }
  return Status::Ok;
}

}  // namespace dlomimic::sim
