#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/control/trajectory.hpp"
#include "dlomimic/math/so3.hpp"

using namespace dlomimic;

namespace {

Trajectory rotating_line(int T) {
  Eigen::MatrixXd poses(T, 7), wrenches(T, 6);
  for (int i = 0; i < T; ++i) {
    const Quaternion q(Eigen::AngleAxisd(0.1 * i, Vector3::UnitZ()));
    poses.row(i) << 0.01 * i, 0.0, 1.0, q.w(), q.x(), q.y(), q.z();
    wrenches.row(i) << i, 0, 0, 0, 0, -i;
  }
  return Trajectory(poses, wrenches, 0.001);
}

}  // namespace

TEST(Trajectory, SamplesLinearAndSlerpAndClamps) {
  const Trajectory traj = rotating_line(5);
  EXPECT_EQ(traj.size(), 5u);
  EXPECT_DOUBLE_EQ(traj.duration(), 0.004);
  Vector7 pose;
  Vector6 wrench;
  ASSERT_EQ(traj.sample(2.25, pose, wrench), Status::Ok);
  EXPECT_NEAR(pose[0], 0.0225, 1e-12);
  EXPECT_NEAR(wrench[0], 2.25, 1e-12);
  const Quaternion q(pose[3], pose[4], pose[5], pose[6]);
  EXPECT_NEAR(q.angularDistance(Quaternion(Eigen::AngleAxisd(0.225, Vector3::UnitZ()))), 0, 1e-12);
  traj.sample(99.0, pose, wrench);
  EXPECT_NEAR(pose[0], 0.04, 1e-12);
  traj.sample(-3.0, pose, wrench);
  EXPECT_NEAR(pose[0], 0.0, 1e-12);
  EXPECT_EQ(traj.sample(std::nan(""), pose, wrench), Status::InvalidInput);
}

TEST(Trajectory, NormalisesQuaternionsWithinToleranceAndRejectsOthers) {
  Eigen::MatrixXd poses(2, 7), wrenches = Eigen::MatrixXd::Zero(2, 6);
  poses << 0, 0, 0, 1.0005, 0, 0, 0, 0, 0, 0, 0.5, 0, 0, 0;
  try {
    Trajectory(poses, wrenches, 0.001);
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "Trajectory.poses row 1: quaternion [qw qx qy qz] has norm 0.5, "
                           "expected 1 within 0.001");
  }
  poses(1, 3) = 1.0;
  const Trajectory traj(poses, wrenches, 0.001);
  EXPECT_DOUBLE_EQ(traj.poses()(0, 3), 1.0);
}

TEST(Trajectory, RejectsShapesNonFiniteAndDt) {
  Eigen::MatrixXd poses = Eigen::MatrixXd::Zero(3, 7);
  poses.col(3).setOnes();
  EXPECT_THROW(Trajectory(poses, Eigen::MatrixXd::Zero(2, 6), 0.001), ParameterError);
  EXPECT_THROW(Trajectory(poses, Eigen::MatrixXd::Zero(3, 6), 0.0), ParameterError);
  Eigen::MatrixXd wrenches = Eigen::MatrixXd::Zero(3, 6);
  wrenches(2, 4) = INFINITY;
  try {
    Trajectory(poses, wrenches, 0.001);
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "Trajectory.wrenches row 2 column 4 is not finite: inf");
  }
}

TEST(Trajectory, SliceKeepsRows) {
  const Trajectory traj = rotating_line(10);
  const Trajectory part = traj.slice(3, 7);
  EXPECT_EQ(part.size(), 4u);
  EXPECT_EQ(part.poses().row(0), traj.poses().row(3));
  EXPECT_THROW(traj.slice(5, 5), ParameterError);
  EXPECT_THROW(traj.slice(0, 11), ParameterError);
}
