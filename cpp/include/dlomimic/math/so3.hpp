#pragma once
// SO(3) helpers on unit quaternions: log/exp maps (rotation vectors), the orientation error of the
// README's convention, and slerp. All functions are allocation-free and safe at angle 0.
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

//! Rotation vector (axis * angle, angle in [0, pi]) of a unit quaternion; q and -q give the same
//! result (shortest arc).
Vector3 log_so3(const Quaternion& q);

//! Unit quaternion of a rotation vector (axis * angle in [rad]).
Quaternion exp_so3(const Vector3& rotation_vector);

//! Orientation error e_r = log(q * q_d^-1) in the base frame [rad] (README convention).
Vector3 orientation_error(const Quaternion& q, const Quaternion& q_d);

//! Spherical linear interpolation from q0 (s = 0) to q1 (s = 1) along the shortest arc.
Quaternion slerp(const Quaternion& q0, const Quaternion& q1, double s);

//! Skew-symmetric matrix of v, so that skew(v) * w = v x w.
Matrix3 skew(const Vector3& v);

}  // namespace dlomimic
