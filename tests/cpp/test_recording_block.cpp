// The recording block writes every ArmState field into the stream the schema names for it.
#include <gtest/gtest.h>

#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/teleop/recording_block.hpp"

namespace dlomimic {
namespace {

// A robot whose every recorded value is distinct: field f of arm a at time t is 100 a + f + t.
class TaggedRobot : public RobotInterface {
 public:
  TaggedRobot() {
    for (int a = 0; a < 2; ++a) {
      ArmState& s = state_[a];
      for (int i = 0; i < 7; ++i) s.pose[i] = 100 * a + 10 + i;
      for (int i = 0; i < 6; ++i) s.wrench[i] = 100 * a + 20 + i;
      for (int i = 0; i < 7; ++i) s.q[i] = 100 * a + 30 + i;
      s.gripper_opening = 100 * a + 41;
      s.gripper_command = 100 * a + 42;
      s.grasp_point = 100 * a + 43;
    }
  }
  double time() const override { return 7.5; }
  double period() const override { return 1e-3; }
  const ArmState& state(Arm arm) const override { return state_[static_cast<int>(arm)]; }
  Vector7 testbed_pose_estimate() const override { return Vector7::Constant(-2.0); }
  Status command_pose(Arm, const Eigen::Ref<const Vector7>&) override { return Status::Ok; }
  Status command_gripper(Arm, double) override { return Status::Ok; }
  Status step() override { return Status::Ok; }
  const std::string& fault() const override { return fault_; }

 private:
  ArmState state_[2];
  std::string fault_;
};

TEST(RecordingBlock, EveryStreamHoldsTheFieldItIsNamedAfter) {
  TaggedRobot robot;
  RecordingBlock block(3, /*with_step=*/true);
  ASSERT_EQ(block.stream_count(), kRecordedStreamCount + 1);
  ASSERT_TRUE(block.record(robot, Vector7::Constant(-1.0), 4));
  ASSERT_EQ(block.size(), 1);
  EXPECT_EQ(block.stream("t")(0, 0), 7.5);
  for (int a = 0; a < 2; ++a) {
    const std::string arm = a == 0 ? "left/" : "right/";
    for (int i = 0; i < 7; ++i) EXPECT_EQ(block.stream((arm + "pose").c_str())(0, i), 100 * a + 10 + i);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(block.stream((arm + "wrench").c_str())(0, i), 100 * a + 20 + i);
    for (int i = 0; i < 7; ++i) {
      EXPECT_EQ(block.stream((arm + "joint_positions").c_str())(0, i), 100 * a + 30 + i);
    }
    EXPECT_EQ(block.stream((arm + "gripper").c_str())(0, 0), 100 * a + 41);
    EXPECT_EQ(block.stream((arm + "gripper_command").c_str())(0, 0), 100 * a + 42);
    EXPECT_EQ(block.stream((arm + "grasp_point").c_str())(0, 0), 100 * a + 43);
  }
  EXPECT_EQ(block.stream("base_pose")(0, 6), -1.0);
  EXPECT_EQ(block.stream("testbed_pose")(0, 6), -2.0);
  EXPECT_EQ(block.stream("step")(0, 0), 4.0);
  for (int i = 0; i < block.stream_count(); ++i) {
    const int columns = block.spec(i).columns;
    EXPECT_EQ(block.stream(i).cols(), columns == 0 ? 1 : columns) << block.spec(i).name;
  }
}

TEST(RecordingBlock, IsFullAtItsCapacityAndNamesAnUnknownStream) {
  TaggedRobot robot;
  RecordingBlock block(2);
  EXPECT_EQ(block.stream_count(), kRecordedStreamCount);
  EXPECT_TRUE(block.record(robot, Vector7::Zero()));
  EXPECT_TRUE(block.record(robot, Vector7::Zero()));
  EXPECT_FALSE(block.record(robot, Vector7::Zero()));
  EXPECT_EQ(block.size(), 2);
  block.clear();
  EXPECT_EQ(block.size(), 0);
  try {
    block.stream("step");
    FAIL() << "no step stream without with_step";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "RecordingBlock: no stream 'step'");
  }
  try {
    RecordingBlock empty(0);
    FAIL() << "capacity 0 accepted";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "RecordingBlock: capacity must be >= 1 samples, got 0");
  }
}

}  // namespace
}  // namespace dlomimic
