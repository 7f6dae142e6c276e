#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/math/so3.hpp"

using namespace dlomimic;

TEST(SO3, LogExpRoundTrip) {
  for (const Vector3 r : {Vector3(0.3, -0.2, 0.9), Vector3(1e-9, 0.0, 2e-9), Vector3(0.0, 3.1, 0.0)}) {
    EXPECT_TRUE(log_so3(exp_so3(r)).isApprox(r, 1e-9) || r.norm() < 1e-8)
        << r.transpose();
  }
}

TEST(SO3, LogMatchesAngleAxis) {
  const Vector3 axis = Vector3(1.0, 2.0, -0.5).normalized();
  const double angle = 1.234;
  const Quaternion q(Eigen::AngleAxisd(angle, axis));
  EXPECT_TRUE(log_so3(q).isApprox(axis * angle, 1e-12));
  // -q is the same rotation: same rotation vector.
  const Quaternion minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_TRUE(log_so3(minus_q).isApprox(axis * angle, 1e-12));
}

TEST(SO3, OrientationErrorIsInBaseFrame) {
  const Quaternion q_d(Eigen::AngleAxisd(0.7, Vector3::UnitX()));
  const Quaternion delta(Eigen::AngleAxisd(0.1, Vector3::UnitZ()));
  // q = delta * q_d: the error must be the base-frame rotation delta, 0.1 about z.
  EXPECT_TRUE(orientation_error(delta * q_d, q_d).isApprox(Vector3(0, 0, 0.1), 1e-12));
}

TEST(SO3, SlerpFollowsTheAnalyticRotation) {
  const Quaternion q0(Eigen::AngleAxisd(0.2, Vector3::UnitY()));
  const Quaternion q1(Eigen::AngleAxisd(1.4, Vector3::UnitY()));
  const Quaternion mid = slerp(q0, q1, 0.25);
  EXPECT_NEAR(mid.angularDistance(Quaternion(Eigen::AngleAxisd(0.5, Vector3::UnitY()))), 0.0, 1e-12);
}

namespace dlomimic {
namespace {

TEST(So3, QuaternionFromMatrixInvertsRotationMatrixOnEveryBranch) {
  // One rotation per branch of Shepperd's method: trace largest, then R_00, R_11, R_22 largest.
  const Vector3 axes[] = {Vector3(0.3, -0.2, 0.9), Vector3(1.0, 0.1, 0.0), Vector3(0.1, 1.0, 0.2),
                          Vector3(0.0, 0.2, 1.0)};
  const double angles[] = {0.4, 3.0, 3.0, 3.0};
  for (int b = 0; b < 4; ++b) {
    const Quaternion q(Eigen::AngleAxisd(angles[b], axes[b].normalized()));
    const Matrix3 R = q.toRotationMatrix();
    const Quaternion back = quaternion_from_matrix(R);
    EXPECT_NEAR(std::abs(back.dot(q)), 1.0, 1e-14) << "branch " << b;
    EXPECT_NEAR(back.norm(), 1.0, 1e-15);
    EXPECT_TRUE(rotation_matrix(back).isApprox(R, 1e-14)) << "branch " << b;
  }
  // 90 deg about z: w = z = sqrt(1/2) (the trace branch gives w > 0).
  Matrix3 Rz;
  Rz << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Quaternion qz = quaternion_from_matrix(Rz);
  EXPECT_NEAR(qz.w(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(qz.z(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(qz.x(), 0.0, 0.0);
  // rotation_matrix normalises: a scaled quaternion is the same rotation.
  EXPECT_TRUE(rotation_matrix(Quaternion(2.0 * qz.coeffs())).isApprox(Rz, 1e-15));
}

}  // namespace
}  // namespace dlomimic
