#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "allocation_counter.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/simulator.hpp"
#include "dlomimic/sim/state_log.hpp"

using namespace dlomimic;
using namespace dlomimic::sim;
using dlomimic::testing::CountAllocations;

TEST(StateLog, SamplesAtItsRateOnTheStepClock) {
  StateLog log(2, 25.0, 100);
  log.schedule(0.0);
  const double q[2] = {1.0, 2.0};
  // 1 ms steps summed like the physics clock: samples at 0, 0.04, 0.08, ... within rounding.
  double t = 0.0;
  log.offer(t, q, {0.0, 0.0, 0.0});
  for (int i = 0; i < 200; ++i) {
    t += 0.001;
    log.offer(t, q, {0.1, 0.2, 0.3});
  }
  ASSERT_EQ(log.size(), 6);  // 0, 40, 80, 120, 160, 200 ms
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(log.times()[k], 0.04 * k, 1e-12);
  EXPECT_EQ(log.qpos()(3, 1), 2.0);
  EXPECT_EQ(log.base_offsets()(0, 2), 0.0);
  EXPECT_EQ(log.base_offsets()(5, 2), 0.3);
}

TEST(StateLog, AFullLogCountsDropsAndKeepsItsSamples) {
  StateLog log(1, 10.0, 3);
  for (int i = 0; i < 6; ++i) {
    const double v[1] = {static_cast<double>(i)};
    log.offer(0.1 * i, v, {0.0, 0.0, 0.0});
  }
  EXPECT_EQ(log.size(), 3);
  EXPECT_EQ(log.dropped(), 3);
  EXPECT_EQ(log.qpos()(2, 0), 2.0);
  log.clear();
  EXPECT_EQ(log.size(), 0);
  EXPECT_EQ(log.dropped(), 3);
}

TEST(StateLog, RejectsBadParameters) {
  EXPECT_THROW(StateLog(0, 25.0, 10), ParameterError);
  EXPECT_THROW(StateLog(3, 0.0, 10), ParameterError);
  EXPECT_THROW(StateLog(3, std::nan(""), 10), ParameterError);
  EXPECT_THROW(StateLog(3, 25.0, 0), ParameterError);
  try {
    StateLog(3, -1.0, 10);
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "StateLog: rate_hz must be finite and > 0 Hz, got -1");
  }
}

TEST(StateLog, TheSimulatorLogsQposWithoutChangingThePhysicsOrAllocating) {
  Simulator logged, plain;
  logged.set_base_offset(0.01, -0.02, 0.001);
  plain.set_base_offset(0.01, -0.02, 0.001);
  logged.reset();
  plain.reset();
  logged.set_gripper(Arm::Left, 50.0);
  plain.set_gripper(Arm::Left, 50.0);
  logged.start_state_log(25.0, 64);
  std::vector<Eigen::VectorXd> expected{plain.qpos()};
  {
    CountAllocations counter;
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(logged.step(1), Status::Ok);
    EXPECT_EQ(counter.count(), 0);
  }
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(plain.step(1), Status::Ok);
    if ((i + 1) % 40 == 0) expected.push_back(plain.qpos());
  }
  EXPECT_EQ(logged.qpos(), plain.qpos());  // bit-identical: the log only reads
  const StateLog& log = *logged.state_log();
  ASSERT_EQ(log.size(), 26);  // t = 0 (the start) and every 40 ms to 1 s
  for (int k = 0; k < log.size(); ++k) {
    EXPECT_NEAR(log.times()[k], 0.04 * k, 1e-9);
    EXPECT_EQ(Eigen::VectorXd(log.qpos().row(k).transpose()), expected[k]) << "sample " << k;
    EXPECT_EQ(log.base_offsets()(k, 1), -0.02);
  }
}

TEST(Simulator, SetQposReproducesARecordedConfiguration) {
  Simulator source, viewer;
  source.set_gripper(Arm::Right, 40.0);
  ASSERT_EQ(source.step(300), Status::Ok);
  viewer.set_qpos(source.qpos());
  EXPECT_TRUE(viewer.ee_pose(Arm::Right).isApprox(source.ee_pose(Arm::Right), 1e-12));
  EXPECT_TRUE(viewer.tube_centerline().isApprox(source.tube_centerline(), 1e-12));
  EXPECT_THROW(viewer.set_qpos(Eigen::VectorXd::Zero(3)), ParameterError);
  Eigen::VectorXd bad = source.qpos();
  bad[5] = std::nan("");
  try {
    viewer.set_qpos(bad);
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "set_qpos: qpos must be finite, got nan at index 5");
  }
}
