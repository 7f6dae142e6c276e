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
