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

namespace {

// q / |q| with |q| summed in index order (as NumPy's norm of a (4,) vector).
void normalize4(double q[4]) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (int i = 0; i < 4; ++i) q[i] /= n;
}

}  // namespace

Quaternion quaternion_from_matrix(const Matrix3& R) {
  const double trace = R(0, 0) + R(1, 1) + R(2, 2);
  int choice = 0;  // the largest of R_00, R_11, R_22, trace (the first one on ties)
  for (int i = 1; i < 3; ++i) {
    if (R(i, i) > R(choice, choice)) choice = i;
  }
  if (trace > R(choice, choice)) choice = 3;
  double q[4];  // w x y z
  if (choice == 3) {
    q[0] = 1.0 + trace;
    q[1] = R(2, 1) - R(1, 2);
    q[2] = R(0, 2) - R(2, 0);
    q[3] = R(1, 0) - R(0, 1);
  } else {
    const int i = choice, j = (i + 1) % 3, k = (j + 1) % 3;
    q[0] = R(k, j) - R(j, k);
    q[1 + i] = 1.0 - trace + 2.0 * R(i, i);
    q[1 + j] = R(j, i) + R(i, j);
    q[1 + k] = R(k, i) + R(i, k);
  }
  // SciPy's norm sums x, y, z, w in that order: the first pass in that order, the second in w-first
  // order (NumPy's norm of the [w x y z] vector).
  const double n = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3] + q[0] * q[0]);
  for (double& c : q) c /= n;
  normalize4(q);
  return Quaternion(q[0], q[1], q[2], q[3]);
}

Matrix3 rotation_matrix(const Quaternion& q_in) {
  double q[4] = {q_in.w(), q_in.x(), q_in.y(), q_in.z()};
  normalize4(q);
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Matrix3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

}  // namespace dlomimic
