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

//! Unit quaternion of a rotation matrix R (used as given, not orthonormalised), by the largest of
//! (trace, R_00, R_11, R_22) (Shepperd's method, with the arithmetic of SciPy's
//! Rotation.from_matrix): the chosen component comes out positive, so w may be negative. The
//! result is normalised twice; the second pass takes the first one's rounding out of |q| and is
//! how dlomimic's grasp and camera poses have always been computed (executions repeat to the
//! last bit).
Quaternion quaternion_from_matrix(const Matrix3& R);

//! Rotation matrix of the quaternion q, normalised first (q must be non-zero).
Matrix3 rotation_matrix(const Quaternion& q);

}  // namespace dlomimic
