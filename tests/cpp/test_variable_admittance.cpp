#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/control/variable_admittance.hpp"
#include "dlomimic/math/so3.hpp"

using namespace dlomimic;

namespace {

Vector7 pose_at(const Vector3& p, const Quaternion& q = Quaternion::Identity()) {
  Vector7 v;
  v << p, q.w(), q.x(), q.y(), q.z();
  return v;
}

}  // namespace

TEST(VariableAdmittance, ConstantForceSettlesWhereStiffnessTimesErrorIsTheForce) {
  VariableAdmittance admittance(AdmittanceParams::paper("normal"));
  const Vector7 reference = pose_at(Vector3(0.3, 0.1, 0.5));
  admittance.reset(reference);
  Vector6 wrench = Vector6::Zero();
  wrench.head<3>() = Vector3(0.0, 6.0, 8.0);  // |F| = 10 N
  Vector7 cmd;
  for (int i = 0; i < 20000; ++i) admittance.step(reference, Vector6::Zero(), wrench, 1e-3, cmd);
  // Along F: (k - p_k s) s = |F|  (ascending branch, s < k / (2 p_k)).
  const double s = (400.0 - std::sqrt(400.0 * 400.0 - 4.0 * 1000.0 * 10.0)) / (2.0 * 1000.0);
  const Vector3 expected = reference.head<3>() + s * Vector3(0.0, 0.6, 0.8);
  EXPECT_TRUE(cmd.head<3>().isApprox(expected, 1e-6)) << cmd.transpose();
  // Sign convention: the end-effector yields towards the external force.
  EXPECT_GT(cmd[2], reference[2]);
}

TEST(VariableAdmittance, ConstantTorqueSettlesAtTorqueOverStiffness) {
  AdmittanceParams params;
  params.K_o = Vector3(40.0, 20.0, 10.0);
  params.D_o = Vector3(40.0, 30.0, 20.0);
  VariableAdmittance admittance(params);
  const Quaternion q_d(Eigen::AngleAxisd(0.4, Vector3(1, 1, 0).normalized()));
  const Vector7 reference = pose_at(Vector3::Zero(), q_d);
  admittance.reset(reference);
  Vector6 wrench = Vector6::Zero();
  wrench.tail<3>() = Vector3(2.0, -1.0, 0.5);
  Vector7 cmd;
  for (int i = 0; i < 30000; ++i) admittance.step(reference, Vector6::Zero(), wrench, 1e-3, cmd);
  const Quaternion q(cmd[3], cmd[4], cmd[5], cmd[6]);
  const Vector3 e_r = orientation_error(q, q_d);
  EXPECT_TRUE(e_r.isApprox(Vector3(2.0 / 40.0, -1.0 / 20.0, 0.5 / 10.0), 1e-6)) << e_r.transpose();
}

TEST(VariableAdmittance, PaperFormLagsARampByDampingOverStiffnessTrackingDoesNot) {
  for (const AdmittanceForm form : {AdmittanceForm::Paper, AdmittanceForm::Tracking}) {
    AdmittanceParams params = AdmittanceParams::paper("zero");
    params.form = form;
    VariableAdmittance admittance(params);
    const double v = 0.05;  // [m/s]
    admittance.reset(pose_at(Vector3::Zero()));
    Vector7 cmd;
    for (int i = 0; i < 15000; ++i) {
      admittance.step(pose_at(Vector3(v * i * 1e-3, 0, 0)), Vector6::Zero(), Vector6::Zero(), 1e-3,
                      cmd);
    }
    const double lag = admittance.error()[0];
    if (form == AdmittanceForm::Paper) {
      EXPECT_NEAR(lag, -600.0 / 400.0 * v, 1e-4);
    } else {
      EXPECT_NEAR(lag, 0.0, 1e-6);
    }
  }
}

TEST(VariableAdmittance, InvalidInputKeepsStateAndCommand) {
  VariableAdmittance admittance(AdmittanceParams{});
  const Vector7 reference = pose_at(Vector3(0.1, 0, 0));
  admittance.reset(pose_at(Vector3::Zero()));
  Vector7 cmd;
  Vector6 wrench = Vector6::Constant(1.0);
  admittance.step(reference, Vector6::Zero(), wrench, 1e-3, cmd);
  const Vector7 before = admittance.pose();
  const Vector6 twist = admittance.twist();
  wrench[3] = std::nan("");
  Vector7 out = Vector7::Zero();
  EXPECT_EQ(admittance.step(reference, Vector6::Zero(), wrench, 1e-3, out), Status::InvalidInput);
  EXPECT_STREQ(admittance.fault(), "wrench");
  EXPECT_EQ(out, before);
  EXPECT_EQ(admittance.pose(), before);
  EXPECT_EQ(admittance.twist(), twist);
  EXPECT_EQ(admittance.step(reference, Vector6::Zero(), Vector6::Zero(), -1.0, out),
            Status::InvalidInput);
  EXPECT_STREQ(admittance.fault(), "dt");
  EXPECT_EQ(admittance.reset(Vector7::Zero()), Status::InvalidInput);  // zero quaternion
  EXPECT_STREQ(admittance.fault(), "pose");
}

TEST(VariableAdmittance, RejectsInvalidParams) {
  AdmittanceParams params;
  params.m = 0.0;
  EXPECT_THROW(VariableAdmittance{params}, ParameterError);
}
