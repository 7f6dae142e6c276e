#include "dlomimic/sim/cartesian_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "dlomimic/math/so3.hpp"
#include "validate.hpp"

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

}  // namespace

void validate(const CartesianControllerParams& p) {
  validate(p.ik);
  require::non_negative("CartesianControllerParams.tracking_gain [1/s]", p.tracking_gain);
  require::positive("CartesianControllerParams.max_joint_lead [rad]", p.max_joint_lead);
  require::non_negative("CartesianControllerParams.limit_clearance [rad]", p.limit_clearance);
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
  const auto vec3 = [](const mjtNum* v) { return Vector3(v[0], v[1], v[2]); };
  const auto quat = [](const mjtNum* q) { return Quaternion(q[0], q[1], q[2], q[3]); };
  site_pos_ = vec3(model->site_pos + 3 * site_id_);
  site_quat_ = quat(model->site_quat + 4 * site_id_);
  std::array<bool, 7> found{};
  for (int b = model->site_bodyid[site_id_]; b != base_id_; b = model->body_parentid[b]) {
    if (b == 0) {
      throw ParameterError("CartesianController: the site '" + prefix + "ee' is not below the body 'base'");
    }
    ChainBody body;
    body.pos = vec3(model->body_pos + 3 * b);
    body.quat = quat(model->body_quat + 4 * b);
    for (int j = model->body_jntadr[b]; j < model->body_jntadr[b] + model->body_jntnum[b]; ++j) {
      int index = -1;
      for (int i = 0; i < 7; ++i) {
        if (model->jnt_qposadr[j] == qpos_adr_[i]) index = i;
      }
      const char* name = mj_id2name(model, mjOBJ_JOINT, j);
      if (index < 0 || body.joint >= 0) {
        throw ParameterError("CartesianController: the chain from 'base' to '" + prefix +
                             "ee' moves with joint '" + std::string(name ? name : "?") +
                             "', which is not one of " + prefix + "joint1..7 (or is a second joint of its body)");
      }
      body.joint = index;
      body.anchor = vec3(model->jnt_pos + 3 * j);
      body.axis = vec3(model->jnt_axis + 3 * j);
      body.q0 = model->qpos0[model->jnt_qposadr[j]];
      found[static_cast<std::size_t>(index)] = true;
    }
    chain_.push_back(body);
  }
  std::reverse(chain_.begin(), chain_.end());
  for (int i = 0; i < 7; ++i) {
    if (!found[static_cast<std::size_t>(i)]) {
      throw ParameterError("CartesianController: joint '" + prefix + "joint" + std::to_string(i + 1) +
                           "' does not move the site '" + prefix + "ee'");
    }
  }
}

void CartesianController::target_kinematics(bool with_jacobian) {
  // mj_kinematics along the chain, in the base body's frame: each body at its parent's pose times
  // its offset, then rotated about its hinge's anchor by q - qpos0.
  Vector3 p = Vector3::Zero();
  Quaternion q = Quaternion::Identity();
  std::array<Vector3, 7> anchor, axis;
  for (const ChainBody& body : chain_) {
    p += q * body.pos;
    q = q * body.quat;
    if (body.joint < 0) continue;
    const std::size_t i = static_cast<std::size_t>(body.joint);
    anchor[i] = p + q * body.anchor;
    axis[i] = q * body.axis;
    q = q * Quaternion(Eigen::AngleAxisd(q_target_[body.joint] - body.q0, body.axis));
    p = anchor[i] - q * body.anchor;
  }
  kinematic_.position = p + q * site_pos_;
  kinematic_.orientation = (q * site_quat_).normalized();
  if (!with_jacobian) return;
  // mj_jacSite for hinges: linear axis x (site - anchor), angular axis.
  for (std::size_t i = 0; i < 7; ++i) {
    J_.block<3, 1>(0, static_cast<Eigen::Index>(i)) = axis[i].cross(kinematic_.position - anchor[i]);
    J_.block<3, 1>(3, static_cast<Eigen::Index>(i)) = axis[i];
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
