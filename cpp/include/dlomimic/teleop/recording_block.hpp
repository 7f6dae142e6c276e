#pragma once
// A preallocated block of recorded 1 kHz samples: every stream of the demonstration schema
// (docs/demonstration_format.md, python/dlomimic/demonstration.py STREAMS). The teleoperation loop
// and the open-loop replay fill one row per control cycle; Python hands a full block to
// DemonstrationWriter.append_block, so no Python code runs per sample.
#include <Eigen/Core>
#include <array>

#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

using RowMatrix7 = Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>;
using RowMatrix6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

//! The recorded streams of one arm, one row per sample.
struct ArmRecord {
  RowMatrix7 pose;                 //!< (n, 7) end-effector pose, base frame [m]
  RowMatrix6 wrench;               //!< (n, 6) external wrench on the end-effector, base [N, Nm]
  Eigen::VectorXd gripper;         //!< (n,) gripper opening [m]
  Eigen::VectorXd gripper_command; //!< (n,) gripper command: 0 open, > 0 closing force [N]
  Eigen::VectorXd grasp_point;     //!< (n,) arc length held [m], 0 = not grasped
  RowMatrix7 joint_positions;      //!< (n, 7) joint positions [rad]
};

//! `capacity` rows of every stream; `size` rows are valid.
struct RecordingBlock {
  explicit RecordingBlock(int capacity = 1000);

  int capacity() const { return static_cast<int>(t.size()); }
  //! Writes row `size` from the robot's current state and increments size. False (nothing
  //! written) when the block is full. Never allocates.
  bool record(const RobotInterface& robot, const Vector7& base_pose);
  void clear() { size = 0; }

  int size = 0;                     //!< valid rows [-]
  Eigen::VectorXd t;                //!< (n,) time [s]
  std::array<ArmRecord, 2> arms;    //!< indexed by Arm (left = 0, right = 1)
  RowMatrix7 base_pose;             //!< (n, 7) robot base pose in the world [m]
  RowMatrix7 testbed_pose;          //!< (n, 7) testbed pose as tracked, base frame [m]
};

}  // namespace dlomimic
