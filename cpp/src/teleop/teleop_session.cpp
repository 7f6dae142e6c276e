#include "dlomimic/teleop/teleop_session.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "dlomimic/math/so3.hpp"
#include "validate.hpp"

namespace dlomimic {
namespace {

// Minimum-jerk profile s(u), its derivative ds/du, u in [0, 1].
void min_jerk(double u, double& s, double& ds) {
  u = std::clamp(u, 0.0, 1.0);
  const double u2 = u * u, u3 = u2 * u;
  s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
  ds = 30.0 * u2 * (1.0 - 2.0 * u + u2);
}

template <class V>
void clamp_norm(V& v, double bound) {
  const double n = v.norm();
  if (n > bound) v *= bound / n;
}

}  // namespace

void HandParams::validate() const {
  require::positive("HandParams.stiffness", stiffness);
  require::positive("HandParams.damping", damping);
  require::positive("HandParams.rotational_stiffness", rotational_stiffness);
  require::positive("HandParams.rotational_damping", rotational_damping);
  require::positive("HandParams.max_force", max_force);
  require::positive("HandParams.max_torque", max_torque);
  require::positive("HandParams.reflex_force", reflex_force);
}

TeleopSession::TeleopSession(RobotInterface& robot, const TeleopSessionParams& params,
                             const Vector7& base_pose)
    : robot_(robot),
      params_(params),
      base_pose_(base_pose),
      couplings_{BilateralCoupling(params.coupling), BilateralCoupling(params.coupling)},
      block_(params.block_capacity) {
  params_.hand.validate();
  require::positive("TeleopSessionParams.wrench_filter_hz", params.wrench_filter_hz, " Hz");
  if (!base_pose.allFinite()) {
    throw ParameterError("TeleopSession: base_pose must be finite");
  }
  reset();
}

void TeleopSession::reset() {
  for (Arm arm : kArms) {
    const int i = index(arm);
    const ArmState& s = robot_.state(arm);
    couplings_[i].reset(s.pose);
    Path& path = paths_[i];
    path.p0 = path.p1 = s.pose.head<3>();
    path.q0 = path.q1 = Quaternion(s.pose[3], s.pose[4], s.pose[5], s.pose[6]).normalized();
    path.t0 = robot_.time();
    path.duration = 0.0;
    push_[i].setZero();
    hand_wrench_[i].setZero();
    gripper_[i] = s.gripper_command;
    wrench_filtered_[i] = s.wrench.allFinite() ? s.wrench : Vector6::Zero();
    reflexes_[i] = 0;
  }
  block_.clear();
}

void TeleopSession::sample_path(const Path& path, double t, Vector3& p, Quaternion& q, Vector3& v,
                                Vector3& w) const {
  if (path.duration <= 0.0 || t >= path.t0 + path.duration) {
    p = path.p1;
    q = path.q1;
    v.setZero();
    w.setZero();
    return;
  }
  double s, ds;
  min_jerk((t - path.t0) / path.duration, s, ds);
  const double rate = ds / path.duration;  // ds/dt [1/s]
  p = path.p0 + s * (path.p1 - path.p0);
  v = rate * (path.p1 - path.p0);
  q = slerp(path.q0, path.q1, s);
  const Vector3 arc = orientation_error(path.q1, path.q0);  // log(q1 q0^-1), base frame
  w = rate * arc;
}

void TeleopSession::move_to(Arm arm, const Vector7& pose, double duration) {
  if (!pose.allFinite() || pose.tail<4>().norm() < 1e-9) {
    throw ParameterError(std::string("TeleopSession.move_to: pose of the ") + to_string(arm) +
                         " arm must be finite with a non-zero quaternion");
  }
  require::non_negative("TeleopSession.move_to: duration", duration, " s");
  Path& path = paths_[index(arm)];
  Vector3 p, v, w;
  Quaternion q;
  sample_path(path, robot_.time(), p, q, v, w);
  path.p0 = p;
  path.q0 = q;
  path.p1 = pose.head<3>();
  path.q1 = Quaternion(pose[3], pose[4], pose[5], pose[6]).normalized();
  if (path.q1.dot(path.q0) < 0.0) path.q1.coeffs() *= -1.0;  // shortest arc
  path.t0 = robot_.time();
  path.duration = duration;
}

void TeleopSession::set_push(Arm arm, const Vector6& wrench) {
  if (!wrench.allFinite()) {
    throw ParameterError(std::string("TeleopSession.set_push: wrench of the ") + to_string(arm) +
                         " arm must be finite");
  }
  push_[index(arm)] = wrench;
}

void TeleopSession::set_gripper(Arm arm, double force) {
  require::non_negative("TeleopSession.set_gripper: force", force, " N");
  gripper_[index(arm)] = force;
}

bool TeleopSession::moving(Arm arm) const {
  const Path& path = paths_[index(arm)];
  return path.duration > 0.0 && robot_.time() < path.t0 + path.duration;
}

Vector7 TeleopSession::intended_pose(Arm arm) const {
  Vector3 p, v, w;
  Quaternion q;
  sample_path(paths_[index(arm)], robot_.time(), p, q, v, w);
  Vector7 out;
  out << p, q.w(), q.x(), q.y(), q.z();
  return out;
}

Status TeleopSession::run(int n) {
  block_.clear();
  n = std::min(n, block_.capacity());
  const double dt = robot_.period();
  const HandParams& h = params_.hand;
  // First-order low-pass, exact discretisation of 1 / (1 + s / (2 pi f_c)).
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * params_.wrench_filter_hz * dt);
  for (int k = 0; k < n; ++k) {
    const double t = robot_.time();
    for (Arm arm : kArms) {
      const int i = index(arm);
      BilateralCoupling& c = couplings_[i];
      const ArmState& s = robot_.state(arm);
      if (s.wrench.allFinite()) wrench_filtered_[i] += alpha * (s.wrench - wrench_filtered_[i]);
      if (wrench_filtered_[i].head<3>().norm() > h.reflex_force) {
        // Reflex: the hand gives way, the intended pose is where the handle is now, at rest.
        Path& path = paths_[i];
        const Vector7& xm = c.state().master_pose;
        path.p0 = path.p1 = xm.head<3>();
        path.q0 = path.q1 = Quaternion(xm[3], xm[4], xm[5], xm[6]);
        path.t0 = t;
        path.duration = 0.0;
        ++reflexes_[i];
      }
      Vector3 p, v, w;
      Quaternion q;
      sample_path(paths_[i], t, p, q, v, w);
      const BilateralCouplingState& cs = c.state();
      const Vector7& xm = cs.master_pose;
      const Quaternion qm(xm[3], xm[4], xm[5], xm[6]);
      Vector3 f = h.stiffness * (p - xm.head<3>()) + h.damping * (v - cs.master_twist.head<3>());
      Vector3 tau = h.rotational_stiffness * orientation_error(q, qm) +
                    h.rotational_damping * (w - cs.master_twist.tail<3>());
      clamp_norm(f, h.max_force);
      clamp_norm(tau, h.max_torque);
      Vector6& fh = hand_wrench_[i];
      fh << f, tau;
      fh += push_[i];
      if (c.step(fh, wrench_filtered_[i], dt) == Status::Ok) {
        robot_.command_pose(arm, c.slave_command());
      }
      robot_.command_gripper(arm, gripper_[i]);
    }
    const Status status = robot_.step();
    block_.record(robot_, base_pose_);
    if (status != Status::Ok) return status;
  }
  return Status::Ok;
}

Status TeleopSession::replay(const Eigen::Ref<const RowMatrix7>& left_pose,
                             const Eigen::Ref<const RowMatrix7>& right_pose,
                             const Eigen::Ref<const Eigen::VectorXd>& left_gripper,
                             const Eigen::Ref<const Eigen::VectorXd>& right_gripper) {
  block_.clear();
  const Eigen::Index rows = left_pose.rows();
  if (right_pose.rows() != rows || left_gripper.size() != rows || right_gripper.size() != rows) {
    return Status::InvalidInput;
  }
  const int n = static_cast<int>(std::min<Eigen::Index>(rows, block_.capacity()));
  for (int k = 0; k < n; ++k) {
    robot_.command_pose(Arm::Left, left_pose.row(k).transpose());
    robot_.command_pose(Arm::Right, right_pose.row(k).transpose());
    robot_.command_gripper(Arm::Left, left_gripper[k]);
    robot_.command_gripper(Arm::Right, right_gripper[k]);
    const Status status = robot_.step();
    block_.record(robot_, base_pose_);
    if (status != Status::Ok) return status;
  }
  return Status::Ok;
}

}  // namespace dlomimic
