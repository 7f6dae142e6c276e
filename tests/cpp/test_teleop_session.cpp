#include <gtest/gtest.h>

#include <cmath>

#include "dlomimic/teleop/teleop_session.hpp"

using namespace dlomimic;

namespace {

// An ideal position-controlled robot: the end-effector IS the command; a horizontal spring wall
// below z_wall pushes up on the right arm's end-effector.
class IdealRobot : public RobotInterface {
 public:
  explicit IdealRobot(double k_wall, double z_wall) : k_wall_(k_wall), z_wall_(z_wall) {
    for (ArmState& s : states_) s.pose << 0.5, 0.0, 0.8, 1.0, 0.0, 0.0, 0.0;
    states_[1].pose[1] = -0.25;
    states_[0].pose[1] = 0.25;
    sense();
  }
  double time() const override { return t_; }
  double period() const override { return 1e-3; }
  const ArmState& state(Arm arm) const override { return states_[static_cast<int>(arm)]; }
  Vector7 testbed_pose_estimate() const override {
    Vector7 v;
    v << 0.7, 0.0, 0.72, 1.0, 0.0, 0.0, 0.0;
    return v;
  }
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override {
    commands_[static_cast<int>(arm)] = pose;
    return Status::Ok;
  }
  Status command_gripper(Arm arm, double force) override {
    states_[static_cast<int>(arm)].gripper_command = force;
    return Status::Ok;
  }
  Status step() override {
    for (int i = 0; i < 2; ++i) states_[i].pose = commands_[i];
    t_ += 1e-3;
    sense();
    return Status::Ok;
  }
  const std::string& fault() const override { return fault_; }

 private:
  void sense() {
    for (int i = 0; i < 2; ++i) {
      commands_[i] = states_[i].pose;
      states_[i].wrench.setZero();
      const double z = states_[i].pose[2];
      if (i == 1 && z < z_wall_) states_[i].wrench[2] = k_wall_ * (z_wall_ - z);
    }
  }
  double k_wall_, z_wall_;
  double t_ = 0.0;
  std::array<ArmState, 2> states_;
  std::array<Vector7, 2> commands_;
  std::string fault_;
};

Vector7 pose_at(double x, double y, double z) {
  Vector7 v;
  v << x, y, z, 1.0, 0.0, 0.0, 0.0;
  return v;
}

}  // namespace

TEST(TeleopSession, FollowsTheMinimumJerkPathAndRecordsEveryCycle) {
  IdealRobot robot(0.0, -1.0);
  TeleopSession session(robot, TeleopSessionParams(), pose_at(-0.7, 0, 0));
  session.move_to(Arm::Left, pose_at(0.6, 0.25, 0.8), 1.0);
  // Halfway through a minimum-jerk path: s(0.5) = 0.5, the peak speed 1.875 x mean.
  ASSERT_EQ(session.run(500), Status::Ok);
  EXPECT_NEAR(session.intended_pose(Arm::Left)[0], 0.55, 1e-3);
  const RecordingBlock& b = session.block();
  ASSERT_EQ(b.size(), 500);
  for (int k = 1; k < b.size(); ++k) EXPECT_NEAR(b.stream("t")(k, 0) - b.stream("t")(k - 1, 0), 1e-3, 1e-12);
  session.run(1000);
  session.run(1000);
  EXPECT_FALSE(session.moving(Arm::Left));
  EXPECT_NEAR(session.block().stream("left/pose")(b.size() - 1, 0), 0.6, 1e-3);
  EXPECT_NEAR(session.block().stream("base_pose")(0, 0), -0.7, 0.0);
}

TEST(TeleopSession, TheHandFeelsTheWallAndStopsWhereTheForcesBalance) {
  const double k_wall = 1.0e4, z_wall = 0.78;
  IdealRobot robot(k_wall, z_wall);
  TeleopSessionParams params;
  TeleopSession session(robot, params, pose_at(-0.7, 0, 0));
  session.move_to(Arm::Right, pose_at(0.5, -0.25, 0.76), 1.0);  // 2 cm into the wall
  for (int i = 0; i < 6; ++i) ASSERT_EQ(session.run(1000), Status::Ok);
  const double f_wall = robot.state(Arm::Right).wrench[2];
  const double k_series =
      1.0 / (1.0 / params.hand.stiffness + 1.0 / params.coupling.slave_stiffness + 1.0 / k_wall);
  EXPECT_NEAR(f_wall, k_series * 0.02, 0.01 * k_series * 0.02);
  EXPECT_NEAR(session.hand_wrench(Arm::Right)[2], -f_wall, 0.01 * f_wall);
  EXPECT_NEAR(session.coupling(Arm::Right).state().feedback[2], f_wall, 0.01 * f_wall);
  EXPECT_EQ(session.reflexes(Arm::Right), 0);
}

TEST(TeleopSession, ReflexGivesWayAboveTheReflexForce) {
  const double k_wall = 1.0e4, z_wall = 0.78;
  IdealRobot robot(k_wall, z_wall);
  TeleopSessionParams params;
  params.hand.reflex_force = 20.0;
  TeleopSession session(robot, params, pose_at(-0.7, 0, 0));
  session.move_to(Arm::Right, pose_at(0.5, -0.25, 0.70), 1.0);  // 8 cm in: > 20 N at rest
  for (int i = 0; i < 4; ++i) session.run(1000);
  EXPECT_GT(session.reflexes(Arm::Right), 0);
  // The hand gave way: the contact force stays near the reflex threshold, far below the
  // k_series * 8 cm = 49 N a stubborn hand would reach.
  EXPECT_LT(robot.state(Arm::Right).wrench[2], 1.5 * params.hand.reflex_force);
}

TEST(TeleopSession, BadArgumentsThrowParameterError) {
  IdealRobot robot(0.0, -1.0);
  TeleopSession session(robot, TeleopSessionParams(), pose_at(-0.7, 0, 0));
  EXPECT_THROW(session.move_to(Arm::Left, pose_at(0.5, 0, 0.8), -1.0), ParameterError);
  Vector7 bad = pose_at(0.5, 0, 0.8);
  bad[3] = 0.0;
  EXPECT_THROW(session.move_to(Arm::Left, bad, 1.0), ParameterError);
  EXPECT_THROW(session.set_gripper(Arm::Left, -1.0), ParameterError);
  TeleopSessionParams p;
  p.hand.stiffness = 0.0;
  EXPECT_THROW(TeleopSession(robot, p, pose_at(0, 0, 0)), ParameterError);
}
