#pragma once
// One step of differential inverse kinematics for a 7-DoF arm (MuJoCo-free, Eigen only):
// damped least squares with adaptive damping near singularities, a null-space posture task towards
// a preferred posture, joint-limit avoidance, and a per-joint step limit (joint velocity limit).
//
//   J# = J^T (J J^T + lambda^2 I)^-1                         (6x7 -> 7x6, damped pseudo-inverse)
//   lambda^2 = lambda_max^2 (1 - (sigma_min / epsilon)^2)    if sigma_min < epsilon, else 0
//   dq = J# dx + (I - J# J) z,   z = dt (k_posture (q_pref - q) + k_limit * push-out-of-margin)
//   dq *= min(1, min_i dq_max_i / |dq_i|)                   (direction kept)
//
// The adaptive damping is Nakamura & Hanafusa's / Maciejewski's: no damping (exact pseudo-inverse,
// so no tracking error) away from singularities, smoothly growing damping as the smallest singular
// value sigma_min of J drops below epsilon. Every call is allocation-free (fixed-size Eigen).
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Matrix67 = Eigen::Matrix<double, 6, 7>;

//! Parameters of the differential IK.
struct DifferentialIkParams {
  double damping_max = 0.05;         //!< lambda_max, damping at a singularity [m] (~[rad])
  double singular_threshold = 0.08;  //!< epsilon: damping starts when sigma_min < epsilon [m]
  double posture_gain = 2.0;         //!< k_posture, null-space pull to the preferred posture [1/s]
  double limit_margin = 0.17;        //!< width of the joint-limit avoidance zone [rad]
  double limit_gain = 10.0;          //!< k_limit, null-space push out of the avoidance zone [1/s]
};

//! Throws ParameterError naming the field and value if a parameter is negative or not finite
//! (singular_threshold must be > 0).
void validate(const DifferentialIkParams& params);

//! Diagnostics of one IK step.
struct DifferentialIkResult {
  Vector7d dq = Vector7d::Zero();  //!< joint displacement for this cycle [rad]
  double sigma_min = 0.0;          //!< smallest singular value of J [m]
  double damping = 0.0;            //!< lambda used this cycle [m]
  double step_scale = 1.0;         //!< scale the joint step limit applied (1 = none)
};

//! Solves one cycle. J is the 6x7 Jacobian [linear; angular] at the measured q, dx the desired
//! end-effector displacement this cycle [dp (m); rotation vector (rad)], q the joint positions the
//! null-space terms act on [rad], q_pref the preferred posture [rad], q_lo/q_hi the joint limits
//! [rad], max_step the per-joint step limit for this cycle (joint velocity limit * dt) [rad], dt
//! the cycle period [s].
DifferentialIkResult differential_ik_step(const DifferentialIkParams& params, const Matrix67& J,
                                          const Vector6& dx, const Vector7d& q,
                                          const Vector7d& q_pref, const Vector7d& q_lo,
                                          const Vector7d& q_hi, const Vector7d& max_step, double dt);

}  // namespace dlomimic
