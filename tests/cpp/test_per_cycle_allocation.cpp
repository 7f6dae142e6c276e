// STYLE.md: the per-cycle calls of the control core never allocate, also on their error paths.
#include <gtest/gtest.h>

#include <cmath>

#include "allocation_counter.hpp"
#include "dlomimic/control/haptic_primitive.hpp"

using namespace dlomimic;
using dlomimic::testing::CountAllocations;

namespace {

Trajectory moving_reference(int T) {
  Eigen::MatrixXd poses(T, 7), wrenches = Eigen::MatrixXd::Zero(T, 6);
  for (int i = 0; i < T; ++i) {
    const double angle = 1e-3 * i;
    poses.row(i) << 0.4 + 1e-4 * i, 0.0, 0.3, std::cos(angle / 2), 0.0, 0.0, std::sin(angle / 2);
    wrenches(i, 2) = -0.01 * i;
  }
  return Trajectory(poses, wrenches, 1e-3);
}

}  // namespace

TEST(PerCycleAllocation, CountsAllocations) {  // the counter itself works
  CountAllocations counter;
  Eigen::VectorXd v(100);
  v.setZero();
  EXPECT_GE(counter.count(), 1);
}

TEST(PerCycleAllocation, TheSettlePhaseNeverAllocates) {
  SettleParams settle;
  settle.enabled = true;
  settle.duration = 1.0;
  HapticPrimitive primitive(moving_reference(300), AdmittanceParams::paper("normal"), TimeWarp{}, 0, settle);
  Vector7 start = primitive.trajectory().poses().row(0).transpose();
  Vector6 wrench = Vector6::Zero();
  wrench[2] = 8.0;  // keeps the hand 20 mm short: the phase runs its whole second
  Vector7 cmd;
  long count = 0;
  {
    CountAllocations counter;
    ASSERT_EQ(primitive.reset(start), Status::Ok);
    for (int k = 0; k < 3000; ++k) primitive.step(wrench, 1e-3, cmd);
    count = counter.count();
  }
  EXPECT_TRUE(primitive.finished());
  EXPECT_GT(primitive.settle_time(), 0.5);
  EXPECT_EQ(count, 0);
}

TEST(PerCycleAllocation, HapticPrimitiveAndItsPartsNeverAllocate) {
  for (const char* form : {"paper", "tracking"}) {
    AdmittanceParams params = AdmittanceParams::paper("high");
    params.form = admittance_form_from_name(form);
    HapticPrimitive primitive(moving_reference(300), params, TimeWarp{});
    VariableAdmittance admittance(params);
    TimeWarp warp;
    const Trajectory reference = moving_reference(50);
    Vector7 start = primitive.trajectory().poses().row(0).transpose();
    start[2] += 0.03;
    Vector6 wrench;
    wrench << 1.0, -2.0, 5.0, 0.1, 0.0, -0.2;
    Vector6 bad = wrench;
    bad[1] = std::nan("");
    Vector7 cmd, pose_d;
    Vector6 wrench_d;
    long count = 0;
    {
      CountAllocations counter;
      ASSERT_EQ(primitive.reset(start), Status::Ok);
      Status status = Status::Ok;
      for (int k = 0; k < 2000; ++k) {  // runs through Finished and keeps stepping on the end
        status = primitive.step(wrench, 1e-3, cmd);
        if (k == 100) primitive.step(bad, 1e-3, cmd);  // InvalidInput path
        if (k == 101) primitive.step(wrench, std::nan(""), cmd);
      }
      EXPECT_EQ(status, Status::Finished);
      admittance.reset(start);
      for (int k = 0; k < 50; ++k) {
        reference.sample(0.7 * k, pose_d, wrench_d);
        admittance.step(pose_d, wrench_d, wrench, 1e-3, cmd);
        warp.advance(admittance.gains().e_norm);
      }
      admittance.step(pose_d, wrench_d, bad, 1e-3, cmd);
      warp.advance(std::nan(""));
      reference.sample(std::nan(""), pose_d, wrench_d);
      adapted_gains(params, Vector3(0.01, -0.02, 0.03));
      count = counter.count();
    }
    EXPECT_EQ(count, 0) << form;
  }
}
