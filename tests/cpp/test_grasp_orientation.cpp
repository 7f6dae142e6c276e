#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/error.hpp"
#include "dlomimic/perception/grasp_orientation.hpp"

using namespace dlomimic;

namespace {

void expect_rotation_with_first_column(const Matrix3& R, const Vector3& n) {
  EXPECT_TRUE((R.transpose() * R).isApprox(Matrix3::Identity(), 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(R.col(0).isApprox(n.normalized(), 1e-12));
}

}  // namespace

TEST(GraspOrientation, KeepsReferenceWhenAxisUnchanged) {
  const Matrix3 R_ref = Eigen::AngleAxisd(0.7, Vector3(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_TRUE(grasp_orientation(R_ref, R_ref.col(0)).isApprox(R_ref, 1e-12));
}

TEST(GraspOrientation, ClosingAxisIsTheClosestToTheReference) {
  const Matrix3 R_ref = Eigen::AngleAxisd(-0.4, Vector3(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const Vector3 n = (R_ref.col(0) + Vector3(0.2, 0.3, -0.1)).normalized();
  const Matrix3 R = grasp_orientation(R_ref, n);
  expect_rotation_with_first_column(R, n);
  // Brute force over the angle about n: no s scores better against s'.
  const Vector3 u = R.col(1), v = R.col(2);
  for (int i = 0; i < 3600; ++i) {
    const double angle = 2.0 * M_PI * i / 3600.0;
    EXPECT_LE((std::cos(angle) * u + std::sin(angle) * v).dot(R_ref.col(1)),
              R.col(1).dot(R_ref.col(1)) + 1e-12);
  }
}

TEST(GraspOrientation, FlipsAnAxisPointingAgainstTheReference) {
  const Matrix3 R_ref = Matrix3::Identity();
  const Vector3 n(-1.0, 0.1, 0.0);
  const Matrix3 R = grasp_orientation(R_ref, n);
  expect_rotation_with_first_column(R, -n);
}

TEST(GraspOrientation, DegenerateCaseKeepsTheApproachAxis) {
  const Matrix3 R_ref = Matrix3::Identity();  // n' = x, s' = y, a' = z
  const Matrix3 R = grasp_orientation(R_ref, Vector3::UnitY());  // n || s'
  expect_rotation_with_first_column(R, Vector3::UnitY());
  EXPECT_TRUE(R.col(2).isApprox(Vector3::UnitZ(), 1e-12));
  EXPECT_TRUE(R.col(1).isApprox(Vector3::UnitZ().cross(Vector3::UnitY()), 1e-12));
}

TEST(GraspOrientation, RejectsBadInput) {
  EXPECT_THROW(grasp_orientation(2.0 * Matrix3::Identity(), Vector3::UnitX()), ParameterError);
  EXPECT_THROW(grasp_orientation(Matrix3::Identity(), Vector3::Zero()), ParameterError);
  Matrix3 reflection = Matrix3::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_THROW(grasp_orientation(reflection, Vector3::UnitX()), ParameterError);
}
