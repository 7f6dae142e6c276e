#include "dlomimic/robot/differential_ik.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dlomimic/error.hpp"
#include "dlomimic/robot/safety.hpp"
#include "validate.hpp"

namespace dlomimic {

void validate(const DifferentialIkParams& p) {
  require::non_negative("DifferentialIkParams.damping_max", p.damping_max);
  require::positive("DifferentialIkParams.singular_threshold", p.singular_threshold);
  require::non_negative("DifferentialIkParams.posture_gain", p.posture_gain);
  require::non_negative("DifferentialIkParams.limit_margin", p.limit_margin);
  require::non_negative("DifferentialIkParams.limit_gain", p.limit_gain);
}

DifferentialIkResult differential_ik_step(const DifferentialIkParams& p, const Matrix67& J,
                                          const Vector6& dx, const Vector7d& q,
                                          const Vector7d& q_pref, const Vector7d& q_lo,
                                          const Vector7d& q_hi, const Vector7d& max_step, double dt) {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  DifferentialIkResult r;
  const Matrix6 JJt = J * J.transpose();
  // Eigen-decomposition of J J^T (6x6, symmetric): eigenvalues are sigma_i^2.
  const Eigen::SelfAdjointEigenSolver<Matrix6> eig(JJt);
  const Vector6 s2 = eig.eigenvalues().cwiseMax(0.0);
  r.sigma_min = std::sqrt(s2[0]);  // ascending order
  const double eps = p.singular_threshold;
  double lambda2 = 0.0;
  if (r.sigma_min < eps) {
    const double ratio = r.sigma_min / eps;
    lambda2 = p.damping_max * p.damping_max * (1.0 - ratio * ratio);
  }
  r.damping = std::sqrt(lambda2);
  // (J J^T + lambda^2 I)^-1 through the eigenbasis; an exactly singular direction without damping
  // (damping_max = 0) is dropped instead of dividing by zero.
  Vector6 inv;
  for (int i = 0; i < 6; ++i) {
    const double d = s2[i] + lambda2;
    inv[i] = d > 1e-12 ? 1.0 / d : 0.0;
  }
  const Matrix6 Winv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::Matrix<double, 7, 6> Jpinv = J.transpose() * Winv;

  // Null-space task: preferred posture plus a push out of the joint-limit margins.
  Vector7d z = p.posture_gain * (q_pref - q);
  for (int i = 0; i < 7; ++i) {
    const double lo = q_lo[i] + p.limit_margin;
    const double hi = q_hi[i] - p.limit_margin;
    if (q[i] < lo) z[i] += p.limit_gain * (lo - q[i]);
    if (q[i] > hi) z[i] += p.limit_gain * (hi - q[i]);
  }
  z *= dt;
  const Eigen::Matrix<double, 7, 7> N = Eigen::Matrix<double, 7, 7>::Identity() - Jpinv * J;
  r.dq = Jpinv * dx + N * z;
  r.step_scale = saturate_joint_step(r.dq, max_step);
  return r;
}

}  // namespace dlomimic
