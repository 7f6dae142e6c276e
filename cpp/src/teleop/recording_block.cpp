#include "dlomimic/teleop/recording_block.hpp"

#include <string>

#include "dlomimic/error.hpp"

namespace dlomimic {

RecordingBlock::RecordingBlock(int capacity) {
  if (capacity < 1) {
    throw ParameterError("RecordingBlock: capacity must be >= 1 samples, got " +
                         std::to_string(capacity));
  }
  t.setZero(capacity);
  for (ArmRecord& a : arms) {
    a.pose.setZero(capacity, 7);
    a.wrench.setZero(capacity, 6);
    a.gripper.setZero(capacity);
    a.gripper_command.setZero(capacity);
    a.grasp_point.setZero(capacity);
    a.joint_positions.setZero(capacity, 7);
  }
  base_pose.setZero(capacity, 7);
  testbed_pose.setZero(capacity, 7);
}

bool RecordingBlock::record(const RobotInterface& robot, const Vector7& base) {
  if (size >= capacity()) return false;
  const int i = size;
  t[i] = robot.time();
  for (Arm arm : kArms) {
    const ArmState& s = robot.state(arm);
    ArmRecord& a = arms[static_cast<int>(arm)];
    a.pose.row(i) = s.pose.transpose();
    a.wrench.row(i) = s.wrench.transpose();
    a.gripper[i] = s.gripper_opening;
    a.gripper_command[i] = s.gripper_command;
    a.grasp_point[i] = s.grasp_point;
    a.joint_positions.row(i) = s.q.transpose();
  }
  base_pose.row(i) = base.transpose();
  testbed_pose.row(i) = robot.testbed_pose_estimate().transpose();
  ++size;
  return true;
}

}  // namespace dlomimic
