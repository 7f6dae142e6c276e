#include "dlomimic/math/so3.hpp"

#include <cmath>

namespace dlomimic {

Vector3 log_so3(const Quaternion& q_in) {
  // Pick the hemisphere with w >= 0 so the angle is in [0, pi] (shortest arc).
  Quaternion q = q_in.w() < 0.0 ? Quaternion(-q_in.w(), -q_in.x(), -q_in.y(), -q_in.z()) : q_in;
  const Vector3 v = q.vec();
  const double s = v.norm();  // sin(angle / 2)
  if (s < 1e-12) {
    // First order: angle * axis ~= 2 * v / w.
    return 2.0 * v / q.w();
  }
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

Quaternion exp_so3(const Vector3& rotation_vector) {
  const double angle = rotation_vector.norm();
  if (angle < 1e-12) {
    const Vector3 half = 0.5 * rotation_vector;
    return Quaternion(1.0, half.x(), half.y(), half.z()).normalized();
  }
  const double half = 0.5 * angle;
  const Vector3 v = rotation_vector * (std::sin(half) / angle);
  return Quaternion(std::cos(half), v.x(), v.y(), v.z());
}

Vector3 orientation_error(const Quaternion& q, const Quaternion& q_d) {
  return log_so3(q * q_d.conjugate());
}

Quaternion slerp(const Quaternion& q0, const Quaternion& q1, double s) {
  // Relative rotation in q0's tangent space, scaled; exact for any angle, stable near zero.
  return exp_so3(s * log_so3(q1 * q0.conjugate())) * q0;
}

Matrix3 skew(const Vector3& v) {
  Matrix3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

}  // namespace dlomimic
