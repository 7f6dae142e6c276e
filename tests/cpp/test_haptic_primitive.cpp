#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/control/haptic_primitive.hpp"

using namespace dlomimic;

namespace {

Trajectory line(int T, double dt = 1e-3) {
  Eigen::MatrixXd poses = Eigen::MatrixXd::Zero(T, 7), wrenches = Eigen::MatrixXd::Zero(T, 6);
  for (int i = 0; i < T; ++i) poses.row(i) << 1e-4 * i, 0, 0.5, 1, 0, 0, 0;
  return Trajectory(poses, wrenches, dt);
}

}  // namespace

TEST(HapticPrimitive, WithoutErrorTauAdvancesByDeltaTauAndFinishes) {
  HapticPrimitive primitive(line(13), AdmittanceParams{}, TimeWarp{});
  Vector7 cmd;
  Status status = Status::Ok;
  int steps = 0;
  // First step: the admittance starts on the reference, e = 0, so tau = 1.2.
  primitive.step(Vector6::Zero(), 1e-3, cmd);
  EXPECT_DOUBLE_EQ(primitive.tau(), 1.2);
  while (status != Status::Finished && steps < 100) {
    status = primitive.step(Vector6::Zero(), 1e-3, cmd);
    ++steps;
  }
  EXPECT_TRUE(primitive.finished());
  EXPECT_LT(steps, 30);
  EXPECT_DOUBLE_EQ(primitive.pose_d()[0], 1e-4 * 12);  // the last sample, clamped
  // Log: row 0 is the first step.
  EXPECT_DOUBLE_EQ(primitive.log()(0, HapticPrimitive::kTau), 1.2);
  EXPECT_DOUBLE_EQ(primitive.log()(0, HapticPrimitive::kKe), 400.0);
  EXPECT_EQ(primitive.log_size(), static_cast<std::size_t>(steps + 1));
}

TEST(HapticPrimitive, TimeWarpUsesTheAdmittanceError) {
  HapticPrimitive primitive(line(1000), AdmittanceParams{}, TimeWarp{});
  Vector7 start;
  start << 0.05, 0, 0.5, 1, 0, 0, 0;  // 5 cm off the first sample
  primitive.reset(start);
  Vector7 cmd;
  primitive.step(Vector6::Zero(), 1e-3, cmd);
  EXPECT_NEAR(primitive.admittance().error()[0], 0.05, 1e-12);
  EXPECT_NEAR(primitive.tau(), std::max(0.2, 1.2 - 10.0 * 0.05), 1e-12);
}

TEST(HapticPrimitive, InvalidWrenchChangesNothing) {
  HapticPrimitive primitive(line(100), AdmittanceParams{}, TimeWarp{});
  Vector7 cmd;
  primitive.step(Vector6::Constant(1.0), 1e-3, cmd);
  const double tau = primitive.tau();
  Vector6 bad = Vector6::Zero();
  bad[0] = INFINITY;
  Vector7 out;
  EXPECT_EQ(primitive.step(bad, 1e-3, out), Status::InvalidInput);
  EXPECT_EQ(out, cmd);
  EXPECT_EQ(primitive.tau(), tau);
  EXPECT_EQ(primitive.log_size(), 1u);
  EXPECT_STREQ(primitive.fault(), "wrench");
}

TEST(HapticPrimitive, FullLogCountsDroppedSteps) {
  HapticPrimitive primitive(line(10), AdmittanceParams{}, TimeWarp{}, 3);
  Vector7 cmd;
  for (int i = 0; i < 5; ++i) primitive.step(Vector6::Zero(), 1e-3, cmd);
  EXPECT_EQ(primitive.log_size(), 3u);
  EXPECT_EQ(primitive.log_dropped(), 2u);
}

TEST(HapticPrimitive, AReferenceOffsetMovesTheWholeResponseByItsTranslation) {
  // Eq. (1) is linear in the position error, so a primitive whose reference and start pose are
  // both moved by o commands exactly the unmoved primitive's poses moved by o, with the same tau.
  const Vector3 o(0.03, -0.02, 0.01);
  HapticPrimitive plain(line(200), AdmittanceParams{}, TimeWarp{});
  HapticPrimitive moved(line(200), AdmittanceParams{}, TimeWarp{});
  ASSERT_EQ(moved.set_reference_offset(o), Status::Ok);
  Vector7 start = line(200).poses().row(0).transpose();
  start[1] += 0.01;  // an initial error, so that the admittance and the time warping both act
  ASSERT_EQ(plain.reset(start), Status::Ok);
  start.head<3>() += o;
  ASSERT_EQ(moved.reset(start), Status::Ok);  // reset keeps the offset
  Vector6 wrench;
  wrench << 2.0, -1.0, 0.5, 0, 0, 0;
  Vector7 a, b;
  for (int i = 0; i < 300; ++i) {
    plain.step(wrench, 1e-3, a);
    moved.step(wrench, 1e-3, b);
    ASSERT_NEAR((b.head<3>() - a.head<3>() - o).norm(), 0.0, 1e-12) << i;
    ASSERT_TRUE(b.tail<4>().isApprox(a.tail<4>(), 1e-12)) << i;
    ASSERT_DOUBLE_EQ(moved.tau(), plain.tau()) << i;
    ASSERT_NEAR((moved.pose_d().head<3>() - plain.pose_d().head<3>() - o).norm(), 0.0, 1e-15) << i;
  }
  EXPECT_TRUE(moved.reference_offset().isApprox(o));
  EXPECT_EQ(moved.set_reference_offset(Vector3(NAN, 0, 0)), Status::InvalidInput);
  EXPECT_TRUE(moved.reference_offset().isApprox(o));  // unchanged
}

// The settle phase against a constant external force F along z, the zero condition (K = k): the
// paper's primitive rests F / k from its final set-point; settling, the hand ends within the
// tolerance of it, or, with F beyond max_force, (F - max_force) / k from it (eq. 1 at rest).
TEST(HapticPrimitive, TheSettlePhaseRemovesTheStaticErrorUpToMaxForce) {
  const AdmittanceParams zero = AdmittanceParams::paper("zero");
  Vector6 wrench = Vector6::Zero();
  const auto rest = [&](const SettleParams& settle, double force) {
    HapticPrimitive primitive(line(3000), zero, TimeWarp{}, 0, settle);
    wrench[2] = force;
    Vector7 cmd;
    for (int k = 0; k < 60000; ++k) primitive.step(wrench, 1e-3, cmd);
    EXPECT_TRUE(primitive.finished());
    return cmd[2] - primitive.trajectory().poses()(2999, 2);
  };
  SettleParams settle;
  EXPECT_NEAR(rest(settle, 4.0), 4.0 / 400.0, 1e-5);  // off: the paper's primitive
  settle.enabled = true;
  EXPECT_LT(std::abs(rest(settle, 4.0)), settle.tolerance);
  settle.max_force = 2.0;
  settle.duration = 50.0;
  EXPECT_NEAR(rest(settle, 6.0), (6.0 - 2.0) / 400.0, 1e-5);
}

TEST(HapticPrimitive, BadSettleParamsThrowNamingTheField) {
  SettleParams settle;
  settle.max_force = -1.0;
  EXPECT_THROW(HapticPrimitive(line(10), AdmittanceParams{}, TimeWarp{}, 0, settle), ParameterError);
  try {
    settle.validate("TaskRunnerParams.settle");
    FAIL() << "no ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "TaskRunnerParams.settle.max_force must be finite and > 0 N, got -1");
  }
}
