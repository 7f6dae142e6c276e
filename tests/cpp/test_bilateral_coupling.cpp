#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/math/so3.hpp"
#include "dlomimic/teleop/bilateral_coupling.hpp"

using namespace dlomimic;

namespace {

Vector7 pose_at(const Vector3& p, const Quaternion& q = Quaternion::Identity()) {
  Vector7 v;
  v << p, q.w(), q.x(), q.y(), q.z();
  return v;
}

// A hand impedance pulling the master handle towards `target` (position only) [N].
Vector6 hand_force(const BilateralCoupling& c, const Vector3& target, double k, double d) {
  Vector6 f = Vector6::Zero();
  f.head<3>() = k * (target - c.master_pose().head<3>()) - d * c.state().master_twist.head<3>();
  return f;
}

}  // namespace

TEST(BilateralCoupling, FreeSpaceMasterAndSlaveAgree) {
  BilateralCoupling c;
  c.reset(pose_at(Vector3(0.5, 0.0, 0.8)));
  const Vector3 target(0.6, 0.1, 0.7);
  double worst = 0.0;
  for (int i = 0; i < 3000; ++i) {
    ASSERT_EQ(c.step(hand_force(c, target, 1500.0, 120.0), Vector6::Zero(), 1e-3), Status::Ok);
    worst = std::max(worst, (c.master_pose() - c.slave_command()).norm());
  }
  // No slave force: the slave impedance stays at rest, the slave command IS the virtual pose.
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT((c.master_pose().head<3>() - target).norm(), 1e-4);
}

TEST(BilateralCoupling, AgainstAWallTheHandFeelsTheContactForce) {
  // Slave in contact with a stiff spring wall at z = 0.75 (k_w = 20 kN/m); the hand wants to go to
  // z = 0.70, 5 cm into the wall. Tolerance: 1e-3 relative at steady state (after 5 s).
  BilateralCouplingParams params;
  BilateralCoupling c(params);
  c.reset(pose_at(Vector3(0.5, 0.0, 0.8)));
  const double k_wall = 2.0e4, z_wall = 0.75, k_hand = 1500.0;
  const Vector3 target(0.5, 0.0, 0.70);
  Vector6 f_slave = Vector6::Zero();
  Vector6 f_hand = Vector6::Zero();
  for (int i = 0; i < 5000; ++i) {
    f_hand = hand_force(c, target, k_hand, 120.0);
    c.step(f_hand, f_slave, 1e-3);
    const double z = c.slave_command()[2];  // ideal position-controlled slave
    f_slave.setZero();
    if (z < z_wall) f_slave[2] = k_wall * (z_wall - z);  // the wall pushes up ON the end-effector
  }
  ASSERT_GT(f_slave[2], 10.0);  // in contact
  // The operator's hand force balances the slave contact force, and the device pushes back on
  // the hand with it.
  EXPECT_NEAR(f_hand[2], -f_slave[2], 1e-3 * f_slave[2]);
  EXPECT_NEAR(c.state().feedback[2], f_slave[2], 1e-3 * f_slave[2]);
  // The slave command sits f / K_s away from the virtual admittance.
  EXPECT_NEAR(c.state().slave_offset[2], f_slave[2] / params.slave_stiffness, 1e-6);
  // Analytic steady state: hand spring, slave spring and wall in series:
  // k_h (z_v - z_t) = F, z_s = z_v + F / K_s, F = k_w (z_wall - z_s).
  const double k_series = 1.0 / (1.0 / k_hand + 1.0 / params.slave_stiffness + 1.0 / k_wall);
  const double f_expected = k_series * (z_wall - target[2]);
  EXPECT_NEAR(f_slave[2], f_expected, 1e-3 * f_expected);
}

TEST(BilateralCoupling, RotationalSlaveOffsetIsTorqueOverStiffness) {
  BilateralCouplingParams params;
  BilateralCoupling c(params);
  const Quaternion q0(Eigen::AngleAxisd(0.3, Vector3(0, 1, 0)));
  c.reset(pose_at(Vector3(0.5, 0.0, 0.8), q0));
  Vector6 f_slave = Vector6::Zero();
  f_slave[3] = 0.8;  // [Nm] about x
  Vector6 f_master = -f_slave;  // the hand holds the virtual admittance still
  for (int i = 0; i < 5000; ++i) c.step(f_master, f_slave, 1e-3);
  const Vector7& m = c.master_pose();
  const Vector7& s = c.slave_command();
  const Vector3 e_r = orientation_error(Quaternion(s[3], s[4], s[5], s[6]),
                                        Quaternion(m[3], m[4], m[5], m[6]));
  EXPECT_NEAR(e_r[0], 0.8 / params.slave_rotational_stiffness, 1e-6);
  EXPECT_NEAR(e_r[1], 0.0, 1e-9);
  EXPECT_NEAR(orientation_error(Quaternion(m[3], m[4], m[5], m[6]), q0).norm(), 0.0, 1e-9);
}

TEST(BilateralCoupling, FreeVirtualAdmittanceReachesForceOverDamping) {
  BilateralCouplingParams params;
  BilateralCoupling c(params);
  c.reset(pose_at(Vector3::Zero()));
  Vector6 f = Vector6::Zero();
  f[0] = 6.0;
  f[5] = 0.3;
  for (int i = 0; i < 3000; ++i) c.step(f, Vector6::Zero(), 1e-3);
  EXPECT_NEAR(c.state().master_twist[0], 6.0 / params.damping, 1e-9);
  EXPECT_NEAR(c.state().master_twist[5], 0.3 / params.rotational_damping, 1e-9);
}

TEST(BilateralCoupling, InvalidInputLeavesStateUnchanged) {
  BilateralCoupling c;
  c.reset(pose_at(Vector3(0.1, 0.2, 0.3)));
  Vector6 f = Vector6::Zero();
  f[0] = 1.0;
  c.step(f, Vector6::Zero(), 1e-3);
  const BilateralCouplingState before = c.state();
  Vector6 bad = Vector6::Zero();
  bad[2] = std::nan("");
  EXPECT_EQ(c.step(bad, Vector6::Zero(), 1e-3), Status::InvalidInput);
  EXPECT_STREQ(c.fault(), "f_master");
  EXPECT_EQ(c.step(f, bad, 1e-3), Status::InvalidInput);
  EXPECT_STREQ(c.fault(), "f_slave");
  EXPECT_EQ(c.step(f, Vector6::Zero(), 0.0), Status::InvalidInput);
  EXPECT_STREQ(c.fault(), "dt");
  EXPECT_EQ(c.state().master_pose, before.master_pose);
  EXPECT_EQ(c.state().slave_command, before.slave_command);
}

TEST(BilateralCoupling, ParamsValidationNamesTheField) {
  BilateralCouplingParams p;
  p.slave_stiffness = -1.0;
  try {
    BilateralCoupling c(p);
    FAIL() << "expected ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("slave_stiffness"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos);
  }
}
