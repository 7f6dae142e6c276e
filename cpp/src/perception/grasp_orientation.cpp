#include "dlomimic/perception/grasp_orientation.hpp"

#include <sstream>

#include "dlomimic/error.hpp"

namespace dlomimic {

Matrix3 grasp_orientation(const Matrix3& R_ref, const Vector3& n_in) {
  if (!R_ref.allFinite() || !(R_ref.transpose() * R_ref).isApprox(Matrix3::Identity(), 1e-6) ||
      R_ref.determinant() < 0.0) {
    std::ostringstream message;
    message << "grasp_orientation: R_ref must be a rotation matrix (orthonormal, det +1), got "
            << R_ref.format(Eigen::IOFormat(Eigen::StreamPrecision, 0, ", ", "; ", "", "", "[", "]"));
    throw ParameterError(message.str());
  }
  if (!n_in.allFinite() || n_in.norm() < 1e-9) {
    std::ostringstream message;
    message << "grasp_orientation: n must be a finite non-zero 3-vector, got ["
            << n_in.transpose() << "]";
    throw ParameterError(message.str());
  }
  Vector3 n = n_in.normalized();
  const Vector3 n_ref = R_ref.col(0);
  const Vector3 s_ref = R_ref.col(1);
  const Vector3 a_ref = R_ref.col(2);
  if (n.dot(n_ref) < 0.0) n = -n;
  const Vector3 s_projected = s_ref - s_ref.dot(n) * n;
  Vector3 s;
  if (s_projected.norm() < kGraspDegenerateTolerance) {
    s = a_ref.cross(n).normalized();  // s' || n: keep a = a' (orthogonal to n)
  } else {
    s = s_projected.normalized();
  }
  Matrix3 R;
  R.col(0) = n;
  R.col(1) = s;
  R.col(2) = n.cross(s);
  return R;
}

}  // namespace dlomimic
