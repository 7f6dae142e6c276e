#include <gtest/gtest.h>

#include <algorithm>

#include "dlomimic/control/adapted_gains.hpp"

using namespace dlomimic;

namespace {

// The paper's construction of eq. (2): R(e) with r_x = e/|e|, r_y = x x r_x (normalised here),
// r_z = r_x x r_y, and the footnote R = I for e = 0 or e along x.
Matrix3 paper_R(const Vector3& e) {
  if (e.norm() == 0.0) return Matrix3::Identity();
  const Vector3 r_x = e.normalized();
  const Vector3 y = Vector3::UnitX().cross(r_x);
  if (y.norm() < 1e-12) return Matrix3::Identity();
  Matrix3 R;
  R.col(0) = r_x;
  R.col(1) = y.normalized();
  R.col(2) = r_x.cross(R.col(1));
  return R;
}

}  // namespace

TEST(AdaptedGains, ClosedFormEqualsThePaperConstruction) {
  const AdmittanceParams p = AdmittanceParams::paper("high");
  for (const Vector3& e : {Vector3(0.01, -0.02, 0.03), Vector3(0.0, 0.2, 0.0), Vector3(-0.05, 0, 0),
                          Vector3(0.07, 0, 0), Vector3(0, 0, 0), Vector3(1e-3, 1e-14, 0)}) {
    const double n = e.norm();
    const Matrix3 R = paper_R(e);
    const Matrix3 K = R * Vector3(std::max(p.k_min, p.k - p.p_k * n), p.k, p.k).asDiagonal() *
                      R.transpose();
    const Matrix3 D = R * Vector3(std::max(p.d_min, p.d - p.p_d * n), p.d, p.d).asDiagonal() *
                      R.transpose();
    const Matrix3 M = R * Vector3(p.m + p.p_m * n, p.m, p.m).asDiagonal() * R.transpose();
    const AdaptedGains g = adapted_gains(p, e);
    EXPECT_TRUE(g.K().isApprox(K, 1e-12)) << e.transpose();
    EXPECT_TRUE(g.D().isApprox(D, 1e-12)) << e.transpose();
    EXPECT_TRUE(g.M().isApprox(M, 1e-12)) << e.transpose();
  }
}

TEST(AdaptedGains, SaturatesAtTheFloors) {
  const AdmittanceParams p = AdmittanceParams::paper("normal");
  const AdaptedGains g = adapted_gains(p, Vector3(0.0, 0.0, -2.0));
  EXPECT_DOUBLE_EQ(g.k_e, p.k_min);
  EXPECT_DOUBLE_EQ(g.d_e, p.d_min);
  EXPECT_DOUBLE_EQ(g.m_e, 8.0 + 100.0 * 2.0);
  EXPECT_TRUE((g.K() * Vector3::UnitZ()).isApprox(p.k_min * Vector3::UnitZ()));
  EXPECT_TRUE((g.K() * Vector3::UnitX()).isApprox(p.k * Vector3::UnitX()));
}
