// Pure logic of the execution layer (primitives, plan validation, the runner's state walk) on a
// kinematic fake robot: the end-effector is exactly where it was commanded, the grasp point is
// what the test says the fingers hold.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "dlomimic/execution/grasp_motion.hpp"
#include "dlomimic/execution/idle_primitive.hpp"
#include "dlomimic/execution/min_jerk_motion.hpp"
#include "dlomimic/execution/support_primitive.hpp"
#include "dlomimic/execution/task_runner.hpp"
#include "allocation_counter.hpp"

namespace dlomimic {
namespace {

Vector7 pose_at(double x, double y, double z) {
  Vector7 p;
  p << x, y, z, 1, 0, 0, 0;
  return p;
}

// Kinematic robot: pose follows the command at once; the tube is "between the fingers" (grasp
// point = tube_arc) when the gripper is closed within 5 mm of tube_position, else 0.
class FakeRobot : public RobotInterface {
 public:
  FakeRobot() {
    for (auto& s : state_) s.pose = pose_at(0.4, 0.0, 0.3);
    state_[1].pose = pose_at(0.4, -0.3, 0.3);
  }
  double time() const override { return t_; }
  double period() const override { return 0.001; }
  const ArmState& state(Arm arm) const override { return state_[static_cast<int>(arm)]; }
  Vector7 testbed_pose_estimate() const override { return pose_at(0.7, 0, 0.72); }
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override {
    cmd_[static_cast<int>(arm)] = pose;
    return Status::Ok;
  }
  Status command_gripper(Arm arm, double force) override {
    grip_[static_cast<int>(arm)] = force;
    return Status::Ok;
  }
  Status step() override {
    t_ += 0.001;
    for (int a = 0; a < 2; ++a) {
      state_[a].pose = cmd_[a];
      state_[a].gripper_command = grip_[a];
      const bool near = (cmd_[a].head<3>() - tube_position).norm() < 0.005;
      // A closed gripper keeps what it closed on (the tube moves with it) until it opens.
      const bool holds = grip_[a] > 0.0 && (near || (latch_grasp && state_[a].grasp_point > 0.0));
      state_[a].grasp_point = (tube_present && holds) ? tube_arc : 0.0;
      state_[a].wrench.setZero();
    }
    return Status::Ok;
  }
  const std::string& fault() const override { return fault_; }

  bool tube_present = true;
  Vector3 tube_position = Vector3(0.5, 0.1, 0.05);
  double tube_arc = 0.25;
  bool latch_grasp = false;  //!< keep holding after moving away (a carry), else only when near

 protected:
  std::array<ArmState, 2> state_;

 private:
  double t_ = 0.0;
  std::array<Vector7, 2> cmd_{pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)};
  std::array<double, 2> grip_{};
  std::string fault_;
};

TEST(TaskRunnerParams, TimeWarpDefaultsAreThePapersEquation4Values) {
  // Sec. IV-B: "dtau = 1.2, dtau_min = 0.2 and p_tau = 10 m^-1", the same as TimeWarp's defaults.
  const TaskRunnerParams params;
  const TimeWarp warp;
  EXPECT_EQ(params.time_warp.delta_tau(), 1.2);
  EXPECT_EQ(params.time_warp.delta_tau_min(), 0.2);
  EXPECT_EQ(params.time_warp.p_tau(), 10.0);
  EXPECT_EQ(params.time_warp.tau(), 0.0);
  EXPECT_EQ(warp.delta_tau(), params.time_warp.delta_tau());
  EXPECT_EQ(warp.delta_tau_min(), params.time_warp.delta_tau_min());
  EXPECT_EQ(warp.p_tau(), params.time_warp.p_tau());
}

TEST(MinJerkMotion, ProfileMatchesThePolynomialAndEndsAtRest) {
  for (double u : {0.0, 0.1, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(MinJerkMotion::profile(u), 10 * std::pow(u, 3) - 15 * std::pow(u, 4) + 6 * std::pow(u, 5), 1e-12);
  }
  // Zero slope at both ends (finite difference), symmetric about the midpoint.
  const double h = 1e-6;
  EXPECT_NEAR((MinJerkMotion::profile(h) - MinJerkMotion::profile(0)) / h, 0.0, 1e-6);
  EXPECT_NEAR((MinJerkMotion::profile(1) - MinJerkMotion::profile(1 - h)) / h, 0.0, 1e-6);
  EXPECT_NEAR(MinJerkMotion::profile(0.5), 0.5, 1e-12);
  MinJerkMotion m;
  ASSERT_EQ(m.plan(pose_at(0, 0, 0), pose_at(0.2, 0, 0), MinJerkParams{0.1, 0.5, 0.3}), Status::Ok);
  EXPECT_NEAR(m.duration(), 2.0, 1e-12);  // 0.2 m at 0.1 m/s
  EXPECT_NEAR(m.sample(1.0)[0], 0.1, 1e-12);
  EXPECT_NEAR(m.sample(5.0)[0], 0.2, 1e-12);
}

TEST(SupportPrimitive, HoldsThePoseItStartedAtAndDetectsALoss) {
  SupportPrimitive support;
  ArmState s;
  s.pose = pose_at(0.5, 0.1, 0.2);
  s.grasp_point = 0.6;
  ASSERT_EQ(support.reset(s), Status::Ok);
  EXPECT_TRUE(support.finished());
  ArmCommand c;
  s.pose = pose_at(0.52, 0.1, 0.2);  // pushed away: the command still holds the start pose
  for (int i = 0; i < 50; ++i) ASSERT_EQ(support.step(s, 0.001, c), Status::Ok);
  EXPECT_TRUE(c.pose.isApprox(pose_at(0.5, 0.1, 0.2)));
  EXPECT_DOUBLE_EQ(c.gripper, SupportParams().grip_force);
  EXPECT_FALSE(support.lost());
  s.grasp_point = 0.0;  // slipped out for more than loss_time = 0.1 s
  for (int i = 0; i < 120; ++i) support.step(s, 0.001, c);
  EXPECT_TRUE(support.lost());
}

TEST(IdlePrimitive, ReleasesRetreatsAndReachesTheRestPose) {
  IdlePrimitive idle;
  ArmState s;
  s.pose = pose_at(0.5, 0.1, 0.1);
  s.gripper_command = 60.0;
  s.grasp_point = 0.25;
  const Vector7 rest = pose_at(0.3, 0.3, 0.4);
  ASSERT_EQ(idle.reset(s, rest), Status::Ok);
  EXPECT_EQ(idle.phase(), IdlePrimitive::Phase::Release);
  ArmCommand c;
  double t = 0.0, min_z = 1.0;
  int steps = 0;
  while (!idle.finished() && steps < 20000) {
    idle.step(s, 0.001, c);
    s.pose = c.pose;
    EXPECT_EQ(c.gripper, 0.0);
    if (t < IdleParams().release_time - 1e-9) EXPECT_TRUE(c.pose.isApprox(pose_at(0.5, 0.1, 0.1)));
    min_z = std::min(min_z, c.pose[2]);
    t += 0.001;
    ++steps;
  }
  ASSERT_TRUE(idle.finished());
  EXPECT_TRUE(c.pose.isApprox(rest, 1e-9));
  // Retreat along -z of the end-effector (identity orientation: world -z) by 6 cm first.
  EXPECT_NEAR(min_z, 0.1 - IdleParams().retreat, 1e-6);
  EXPECT_EQ(idle.step(s, 0.001, c), Status::Finished);
}

TEST(IdlePrimitive, RejectsANonUnitRestPose) {
  IdlePrimitive idle;
  ArmState s;
  s.pose = pose_at(0.5, 0.1, 0.1);
  Vector7 bad = pose_at(0, 0, 0);
  bad[3] = 2.0;
  EXPECT_EQ(idle.reset(s, bad), Status::InvalidInput);
}

TEST(GraspMotion, FailsClearlyWhenTheGripperClosesOnNothing) {
  FakeRobot robot;
  robot.tube_present = false;
  GraspMotion grasp;
  ASSERT_EQ(grasp.reset(robot.state(Arm::Left), pose_at(0.5, 0.1, 0.05), 0.25), Status::Ok);
  ArmCommand c;
  for (int i = 0; i < 20000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  ASSERT_TRUE(grasp.failed());
  EXPECT_FALSE(grasp.finished());
  EXPECT_NE(std::string(grasp.failure()).find("closed on nothing"), std::string::npos) << grasp.failure();
}

TEST(GraspMotion, ApproachesFromAboveAndVerifiesTheArcLength) {
  FakeRobot robot;
  GraspMotion grasp;
  const Vector7 target = pose_at(0.5, 0.1, 0.05);  // identity: approach axis = +z of the world
  ASSERT_EQ(grasp.reset(robot.state(Arm::Left), target, 0.25), Status::Ok);
  ArmCommand c;
  double lowest_open = 1.0;
  for (int i = 0; i < 20000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    if (c.gripper == 0.0) lowest_open = std::min(lowest_open, c.pose[2]);
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  ASSERT_TRUE(grasp.finished()) << grasp.failure();
  EXPECT_NEAR(grasp.measured_grasp_point(), 0.25, 1e-12);
  // The pre-grasp is `approach` behind the target along -z of the tool: with identity
  // orientation it is 8 cm BELOW; the gripper stays open until the target is reached.
  EXPECT_NEAR(lowest_open, 0.05 - GraspMotionParams().approach, 1e-6);
  EXPECT_GT(c.gripper, 0.0);
  // A grasp at the wrong place fails naming both arc lengths.
  GraspMotion wrong;
  wrong.reset(robot.state(Arm::Left), target, 0.60);
  for (int i = 0; i < 20000 && !wrong.failed() && !wrong.finished(); ++i) {
    wrong.step(robot.state(Arm::Left), 0.001, c);
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  ASSERT_TRUE(wrong.failed());
  EXPECT_NE(std::string(wrong.failure()).find("expected 0.6000"), std::string::npos) << wrong.failure();
}

TaskPlan grasp_and_move_plan(const Vector7& rest_left, const Vector7& rest_right) {
  TaskPlan plan;
  Trajectory::Poses poses(301, 7);
  for (int i = 0; i <= 300; ++i) poses.row(i) = pose_at(0.5, 0.1 + 0.1 * i / 300.0, 0.05).transpose();
  plan.chunks.emplace_back(poses, Eigen::MatrixXd::Zero(301, 6), 0.001);
  const IdleSpec il{rest_left}, ir{rest_right};
  const GraspSpec g{pose_at(0.5, 0.1, 0.05), 0.25};
  const ManipulateSpec m{0};
  plan.steps = {{0, 1, il, ir}, {1, 2, g, ir}, {2, 3, m, ir}, {3, 4, il, ir}};
  return plan;
}

TEST(TaskRunner, WalksThePlanPausingForTheGraspTarget) {
  FakeRobot robot;
  const Vector7 rest_l = pose_at(0.4, 0.0, 0.3), rest_r = pose_at(0.4, -0.3, 0.3);
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(rest_l, rest_r), params);
  RunReason r = runner.run(1000000);
  ASSERT_EQ(r, RunReason::NeedGraspTarget);
  EXPECT_EQ(runner.current_step(), 1);
  EXPECT_EQ(runner.pending_grasp_arm(), Arm::Left);
  EXPECT_NEAR(runner.pending_grasp()->arc_length, 0.25, 1e-12);
  EXPECT_EQ(runner.set_grasp_target(Arm::Right, pose_at(0.5, 0.1, 0.05)), Status::InvalidInput);
  ASSERT_EQ(runner.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05)), Status::Ok);
  r = runner.run(1000000);
  ASSERT_EQ(r, RunReason::Done) << runner.message();
  EXPECT_EQ(runner.run(10), RunReason::Done);  // sticky
  // The haptic primitive reached the end of its chunk; the arm ended at rest, gripper open.
  EXPECT_TRUE(runner.haptic(0).finished());
  EXPECT_TRUE(robot.state(Arm::Left).pose.isApprox(rest_l, 1e-9));
  EXPECT_EQ(robot.state(Arm::Left).gripper_command, 0.0);
  // Every cycle was recorded, time strictly increasing, step index non-decreasing 0..3.
  const int n = runner.block_size();
  EXPECT_EQ(n, runner.cycles());
  for (int i = 1; i < n; ++i) {
    ASSERT_GT(runner.block(0)(i, 0), runner.block(0)(i - 1, 0));
    ASSERT_GE(runner.block(15)(i, 0), runner.block(15)(i - 1, 0));
  }
  EXPECT_EQ(runner.block(15)(n - 1, 0), 3.0);
  EXPECT_EQ(TaskRunner::stream_names().size(), 16u);
}

TEST(TaskRunner, StopsWithGraspFailedNamingTheArm) {
  FakeRobot robot;
  robot.tube_present = false;
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  ASSERT_EQ(runner.run(1000000), RunReason::NeedGraspTarget);
  runner.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05));
  ASSERT_EQ(runner.run(1000000), RunReason::GraspFailed);
  EXPECT_NE(runner.message().find("left grasp failed: the gripper closed on nothing"), std::string::npos)
      << runner.message();
}

TEST(TaskRunner, BlockFullAndTimeoutAreReported) {
  FakeRobot robot;
  TaskRunnerParams params;
  params.block_capacity = 10;
  params.timeout = 0.05;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.3, -0.3, 0.4)), params);
  ASSERT_EQ(runner.run(100), RunReason::BlockFull);
  EXPECT_EQ(runner.block_size(), 10);
  RunReason r = RunReason::BlockFull;
  while (r == RunReason::BlockFull) {
    runner.clear_block();
    r = runner.run(100);
  }
  EXPECT_EQ(r, RunReason::Timeout);
}

TEST(TaskPlan, RejectsInadmissiblePlansNamingTheStep) {
  TaskPlan plan = grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3));
  plan.steps[2].right = ManipulateSpec{0};  // both arms manipulating
  try {
    plan.validate();
    FAIL() << "expected ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_NE(std::string(e.what()).find("step 2: inadmissible combined state"), std::string::npos) << e.what();
  }
  TaskPlan no_chunk = grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3));
  no_chunk.steps[2].left = ManipulateSpec{3};
  EXPECT_THROW(no_chunk.validate(), ParameterError);
  EXPECT_THROW(TaskPlan().validate(), ParameterError);
}

}  // namespace
}  // namespace dlomimic

namespace dlomimic {
namespace {

TEST(TaskRunner, ReplayBaselineCommandsTheReferenceAtItsOwnSpeed) {
  FakeRobot robot;
  TaskRunnerParams params;
  params.block_capacity = 100000;
  params.replay = true;
  TaskPlan plan = grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3));
  TaskRunner runner(robot, plan, params);
  ASSERT_EQ(runner.run(1000000), RunReason::NeedGraspTarget);
  runner.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05));
  ASSERT_EQ(runner.run(1000000), RunReason::Done) << runner.message();
  // During M (step 2) the kinematic arm is exactly at the reference sample k of its k-th cycle:
  // y = 0.1 + 0.1 k / 300, so the M state lasts 300 cycles (the chunk's 0.3 s) plus one.
  int first = -1, count = 0;
  for (int i = 0; i < runner.block_size(); ++i) {
    if (runner.block(15)(i, 0) != 2.0) continue;
    if (first < 0) first = i;
    const double k = i - first;
    EXPECT_NEAR(runner.block(1)(i, 1), 0.1 + 0.1 * std::min(k, 300.0) / 300.0, 1e-9) << i;
    ++count;
  }
  EXPECT_EQ(count, 300);
  EXPECT_FALSE(runner.haptic(0).tau() > 0.0);  // the admittance did not run
}

}  // namespace
}  // namespace dlomimic

namespace dlomimic {
namespace {

TEST(SupportPrimitive, RepeatsTheDemonstratedSupportMotionRelativeToItsPose) {
  SupportPrimitive support;
  ArmState s;
  s.pose = pose_at(0.52, 0.41, 0.76);  // where the arm really grasped (vision, perturbed base)
  s.grasp_point = 1.0;
  // Demonstrated: lifted by 13 cm and moved 19 cm forward while supporting.
  ASSERT_EQ(support.reset(s, pose_at(0.50, 0.40, 0.757), pose_at(0.69, 0.40, 0.887)), Status::Ok);
  EXPECT_FALSE(support.finished());
  ArmCommand c;
  int n = 0;
  while (!support.finished() && n < 100000) {
    support.step(s, 0.001, c);
    ++n;
  }
  ASSERT_TRUE(support.finished());
  EXPECT_TRUE(c.pose.isApprox(pose_at(0.71, 0.41, 0.89), 1e-9)) << c.pose.transpose();
  // Minimum-jerk durations at the default 0.08 m/s: the rise of 0.13 m, then 0.19 m across
  // (lift_first); as one straight line (lift_first = false) |d| = 0.2302 m -> 2.88 s.
  const double v = SupportParams().motion.speed;
  EXPECT_NEAR(n * 0.001, 0.13 / v + 0.19 / v, 2e-3);
  SupportParams straight;
  straight.lift_first = false;
  SupportPrimitive line(straight);
  ASSERT_EQ(line.reset(s, pose_at(0.50, 0.40, 0.757), pose_at(0.69, 0.40, 0.887)), Status::Ok);
  for (n = 0; !line.finished() && n < 100000; ++n) line.step(s, 0.001, c);
  EXPECT_TRUE(c.pose.isApprox(pose_at(0.71, 0.41, 0.89), 1e-9)) << c.pose.transpose();
  EXPECT_NEAR(n * 0.001, std::hypot(0.19, 0.13) / v, 2e-3);
}

TEST(GraspMotion, CarriesTheTubeAsDemonstratedAfterTheGrasp) {
  FakeRobot robot;
  GraspMotion grasp;
  const Vector7 target = pose_at(0.5, 0.1, 0.05);
  ASSERT_EQ(grasp.reset(robot.state(Arm::Left), target, 0.25, pose_at(0.49, 0.12, 0.05),
                        pose_at(0.59, 0.12, 0.15)),
            Status::Ok);
  ArmCommand c;
  for (int i = 0; i < 50000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  ASSERT_TRUE(grasp.finished()) << grasp.failure();
  EXPECT_TRUE(c.pose.isApprox(pose_at(0.6, 0.1, 0.15), 1e-9)) << c.pose.transpose();
}

// The carry's path after the verified grasp: lift_first rises to the end height at the grasp's
// x, y and then moves across; without it, x and z change together along one line.
std::vector<Vector3> carry_path(bool lift_first) {
  FakeRobot robot;
  GraspMotionParams params;
  params.lift_first = lift_first;
  GraspMotion grasp(params);
  const Vector7 target = pose_at(0.5, 0.1, 0.05);
  EXPECT_EQ(grasp.reset(robot.state(Arm::Left), target, 0.25, pose_at(0.49, 0.12, 0.05),
                        pose_at(0.59, 0.12, 0.15)),
            Status::Ok);
  ArmCommand c;
  std::vector<Vector3> path;
  for (int i = 0; i < 50000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    if (grasp.phase() == GraspMotion::Phase::Lift) path.push_back(c.pose.head<3>());
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  EXPECT_TRUE(grasp.finished()) << grasp.failure();
  EXPECT_TRUE(c.pose.isApprox(pose_at(0.6, 0.1, 0.15), 1e-9)) << c.pose.transpose();
  return path;
}

TEST(SupportPrimitive, RisesBeforeItMovesAcross) {
  for (const bool lift_first : {true, false}) {
    SupportParams params;
    params.lift_first = lift_first;
    SupportPrimitive support(params);
    ArmState s;
    s.pose = pose_at(0.5, 0.4, 0.05);
    s.grasp_point = 1.0;
    // Demonstrated: 0.18 m across and 0.13 m up; applied to the current pose.
    ASSERT_EQ(support.reset(s, pose_at(0.5, 0.4, 0.04), pose_at(0.68, 0.4, 0.17)), Status::Ok);
    ArmCommand c;
    int steps = 0;
    while (!support.finished() && steps < 20000) {
      support.step(s, 0.001, c);
      const Vector3 p = c.pose.head<3>();
      if (lift_first && p.z() < 0.18 - 1e-9) EXPECT_NEAR(p.x(), 0.5, 1e-9) << p.transpose();
      if (!lift_first) EXPECT_NEAR((p.z() - 0.05) / 0.13, (p.x() - 0.5) / 0.18, 1e-9) << p.transpose();
      ++steps;
    }
    ASSERT_TRUE(support.finished());
    EXPECT_TRUE(c.pose.isApprox(pose_at(0.68, 0.4, 0.18), 1e-9)) << c.pose.transpose();
  }
}

TEST(GraspMotion, RisesBeforeItCarriesAcross) {
  const auto rise = carry_path(true), line = carry_path(false);
  ASSERT_FALSE(rise.empty());
  ASSERT_FALSE(line.empty());
  for (const auto& p : rise) {
    // x leaves the grasp's 0.5 m only once z is at the carried 0.15 m.
    if (p.z() < 0.15 - 1e-9) EXPECT_NEAR(p.x(), 0.5, 1e-9) << p.transpose();
    EXPECT_NEAR(p.y(), 0.1, 1e-9);
  }
  for (const auto& p : line) {
    // One straight line from (0.5, 0.1, 0.05) to (0.6, 0.1, 0.15): z - 0.05 = x - 0.5.
    EXPECT_NEAR(p.z() - 0.05, p.x() - 0.5, 1e-9) << p.transpose();
  }
  EXPECT_GT(rise.size(), line.size());  // two moves take longer than one
}

}  // namespace
}  // namespace dlomimic

namespace dlomimic {
namespace {

// Left grasps (vision target 1 cm off the demonstrated grasp) and carries, then supports with a
// demonstrated motion while the right grasps. Returns the left pose at the end of steps 1 and 2.
TaskPlan carry_plan() {
  TaskPlan plan = grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3));
  // Demonstrated: 10 cm forward and up while grasping, then the support motion.
  const GraspSpec g{pose_at(0.49, 0.12, 0.05), 0.25, pose_at(0.59, 0.12, 0.15)};
  const SupportSpec s{DemonstratedMotion{pose_at(0.59, 0.12, 0.15), pose_at(0.59, 0.22, 0.20)}};
  const GraspSpec gr{pose_at(0.5, 0.1, 0.05), 0.25};
  const IdleSpec il{pose_at(0.4, 0, 0.3)};
  const ManipulateSpec m{0};
  plan.steps = {plan.steps[0], {1, 2, g, plan.steps[0].right}, {2, 3, s, gr}, {3, 4, il, m}};
  return plan;
}

std::array<Vector3, 2> carry_ends(bool absolute, bool absolute_height = false, double target_z = 0.05) {
  FakeRobot robot;
  robot.latch_grasp = true;
  robot.tube_position.z() = target_z;  // where the vision finds it
  const TaskPlan plan = carry_plan();
  TaskRunnerParams params;
  params.block_capacity = 200000;
  params.absolute_carry = absolute;
  params.absolute_carry_height = absolute_height;
  TaskRunner runner(robot, plan, params);
  RunReason r = runner.run(1000000);
  for (int grasps = 0; r == RunReason::NeedGraspTarget && grasps < 3; ++grasps) {
    EXPECT_EQ(runner.set_grasp_target(runner.pending_grasp_arm(), pose_at(0.5, 0.1, target_z)), Status::Ok);
    r = runner.run(1000000);
  }
  EXPECT_EQ(r, RunReason::Done) << runner.message();
  std::array<Vector3, 2> ends{Vector3::Constant(NAN), Vector3::Constant(NAN)};
  for (int i = 0; i < runner.block_size(); ++i) {
    const double step = runner.block(15)(i, 0);
    if (step == 1.0 || step == 2.0) ends[static_cast<int>(step) - 1] = runner.block(1).row(i).head<3>();
  }
  return ends;
}

TEST(TaskRunner, RelativeCarryRepeatsTheDemonstratedDisplacementFromTheRealGrasp) {
  const auto ends = carry_ends(false);
  // Grasped at the target (0.5, 0.1, 0.05), moved by (0.10, 0, 0.10), then by (0, 0.10, 0.05).
  EXPECT_TRUE(ends[0].isApprox(Vector3(0.60, 0.10, 0.15), 1e-9)) << ends[0].transpose();
  EXPECT_TRUE(ends[1].isApprox(Vector3(0.60, 0.20, 0.20), 1e-9)) << ends[1].transpose();
}

TEST(TaskRunner, EachArmStartsThePrimitiveOfItsSpecAndRunsEveryKindWithoutAllocating) {
  FakeRobot robot;
  robot.latch_grasp = true;
  TaskRunnerParams params;
  params.block_capacity = 200000;
  TaskRunner runner(robot, carry_plan(), params);
  EXPECT_EQ(runner.pending_grasp(), nullptr);  // step 0 is I_l I_r
  std::int64_t allocations = 0;
  std::vector<int> pending_steps;
  RunReason r = RunReason::CyclesDone;
  for (int pauses = 0; pauses < 4; ++pauses) {
    {
      dlomimic::testing::CountAllocations counter;
      r = runner.run(1000000);
      allocations += counter.count();
    }
    if (r != RunReason::NeedGraspTarget) break;
    // The pending grasp is the spec of that arm in that step: the left one carries, the right not.
    const GraspSpec* grasp = runner.pending_grasp();
    ASSERT_NE(grasp, nullptr);
    EXPECT_EQ(grasp->carry_to.has_value(), runner.pending_grasp_arm() == Arm::Left);
    pending_steps.push_back(runner.current_step());
    ASSERT_EQ(runner.set_grasp_target(runner.pending_grasp_arm(), pose_at(0.5, 0.1, 0.05)), Status::Ok);
  }
  ASSERT_EQ(r, RunReason::Done) << runner.message();
  EXPECT_EQ(pending_steps, (std::vector<int>{1, 2}));
  EXPECT_EQ(allocations, 0);
  // Step 3 (I_l M_r): the right arm ran the haptic primitive of chunk 0 to its end; the left
  // released (gripper open) and went to its rest pose.
  EXPECT_TRUE(runner.haptic(0).finished());
  EXPECT_EQ(robot.state(Arm::Left).gripper_command, 0.0);
  EXPECT_TRUE(robot.state(Arm::Left).pose.isApprox(pose_at(0.4, 0, 0.3), 1e-9));
}

TEST(TaskPlan, ChecksEachKindsOwnFieldsNamingTheStepArmAndKind) {
  const auto message = [](const TaskPlan& plan) {
    try {
      plan.validate();
    } catch (const ParameterError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  TaskPlan plan = carry_plan();
  EXPECT_EQ(message(plan), "no error");
  std::get<GraspSpec>(plan.steps[1].left).arc_length = 0.0;
  EXPECT_EQ(message(plan), "TaskPlan step 1 (left, G): arc length to grasp must be finite and > 0 m, got 0");
  plan = carry_plan();
  std::get<GraspSpec>(plan.steps[1].left).carry_to = pose_at(0.5, 0.1, 0.1) * 2.0;
  EXPECT_EQ(message(plan), "TaskPlan step 1 (left, G): carry_to must be a finite pose with a unit quaternion");
  plan = carry_plan();
  std::get<SupportSpec>(plan.steps[2].left).motion->end[3] = NAN;
  EXPECT_EQ(message(plan), "TaskPlan step 2 (left, S): motion end must be a finite pose with a unit quaternion");
  plan = carry_plan();
  std::get<IdleSpec>(plan.steps[3].left).rest[3] = 0.0;
  EXPECT_EQ(message(plan), "TaskPlan step 3 (left, I): rest pose must be a finite pose with a unit quaternion");
  plan = carry_plan();
  plan.steps[3].right = ManipulateSpec{-1};
  EXPECT_EQ(message(plan), "TaskPlan step 3 (right, M): chunk index -1 is not in [0, 1)");
}

TEST(TaskRunner, AbsoluteCarryEndsAtTheDemonstratedPositions) {
  const auto ends = carry_ends(true);
  // The demonstrated end positions in the base frame, whatever the grasp target was.
  EXPECT_TRUE(ends[0].isApprox(Vector3(0.59, 0.12, 0.15), 1e-9)) << ends[0].transpose();
  EXPECT_TRUE(ends[1].isApprox(Vector3(0.59, 0.22, 0.20), 1e-9)) << ends[1].transpose();
}

TEST(CarryStart, EachModeMovesTheDemonstratedStartSoThatTheCarryEndsWhereItShould) {
  // Demonstrated (0.59, 0.12, 0.15) -> end; the arm really at (0.60, 0.10, 0.19): the carry goes
  // by end - start, so relative keeps the start, absolute takes the arm's position, height its z.
  const Vector7 reference = pose_at(0.59, 0.12, 0.15), actual = pose_at(0.60, 0.10, 0.19);
  EXPECT_TRUE(carry_start(reference, actual, CarryMode::Relative).isApprox(reference, 1e-12));
  EXPECT_TRUE(carry_start(reference, actual, CarryMode::Absolute).head<3>().isApprox(Vector3(0.60, 0.10, 0.19), 1e-12));
  EXPECT_TRUE(carry_start(reference, actual, CarryMode::Height).head<3>().isApprox(Vector3(0.59, 0.12, 0.19), 1e-12));
  EXPECT_TRUE(carry_start(reference, actual, CarryMode::Height).tail<4>().isApprox(reference.tail<4>(), 1e-12));
}

TEST(TaskRunner, HeightCarryEndsAtTheDemonstratedHeightWithTheRelativeXY) {
  // The tube found 3 cm higher than demonstrated (0.08 against 0.05): the relative carry ends 3 cm
  // higher than the demonstrated end, the height carry at the demonstrated end height; x, y alike.
  const auto relative = carry_ends(false, false, 0.08), height = carry_ends(false, true, 0.08);
  EXPECT_TRUE(relative[0].isApprox(Vector3(0.60, 0.10, 0.18), 1e-9)) << relative[0].transpose();
  EXPECT_TRUE(relative[1].isApprox(Vector3(0.60, 0.20, 0.23), 1e-9)) << relative[1].transpose();
  EXPECT_TRUE(height[0].isApprox(Vector3(0.60, 0.10, 0.15), 1e-9)) << height[0].transpose();
  EXPECT_TRUE(height[1].isApprox(Vector3(0.60, 0.20, 0.20), 1e-9)) << height[1].transpose();  // the Support too
  const auto absolute = carry_ends(true, true, 0.08);  // absolute wins: the whole end position
  EXPECT_TRUE(absolute[0].isApprox(Vector3(0.59, 0.12, 0.15), 1e-9)) << absolute[0].transpose();
}

}  // namespace
}  // namespace dlomimic

// ---- robots without contact sensing, non-finite states, real-time pacing (issue 11)
#include <chrono>
#include <thread>

#include "allocation_counter.hpp"

namespace dlomimic {
namespace {

// The FakeRobot's kinematics seen through a robot without contact sensing: grasp point NaN, and
// the opening of a parallel gripper: open 0.07 m, closed on the tube 0.04 m, closed on nothing 0 m.
// From `nan_wrench_at` [s] on, the left wrench is NaN.
class NoContactSensing : public RobotInterface {
 public:
  double time() const override { return inner.time(); }
  double period() const override { return inner.period(); }
  const ArmState& state(Arm arm) const override {
    ArmState& s = state_[static_cast<int>(arm)];
    s = inner.state(arm);
    s.gripper_opening = s.gripper_command <= 0.0 ? 0.07 : (s.grasp_point > 0.0 ? 0.04 : 0.0);
    s.grasp_point = std::numeric_limits<double>::quiet_NaN();
    if (arm == Arm::Left && inner.time() >= nan_wrench_at - 1e-9) s.wrench[2] = std::nan("");
    return s;
  }
  Vector7 testbed_pose_estimate() const override { return inner.testbed_pose_estimate(); }
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override { return inner.command_pose(arm, pose); }
  Status command_gripper(Arm arm, double force) override { return inner.command_gripper(arm, force); }
  Status step() override { return inner.step(); }
  const std::string& fault() const override { return inner.fault(); }

  FakeRobot inner;
  double nan_wrench_at = 1e9;

 private:
  mutable std::array<ArmState, 2> state_;
};

RunReason run_with_target(TaskRunner& runner) {
  RunReason r = runner.run(1000000);
  while (r == RunReason::NeedGraspTarget) {
    runner.set_grasp_target(runner.pending_grasp_arm(), pose_at(0.5, 0.1, 0.05));
    r = runner.run(1000000);
  }
  return r;
}

TEST(TaskRunner, WithoutAGraspPointTheGraspIsVerifiedByTheGripperOpening) {
  NoContactSensing robot;
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  EXPECT_EQ(run_with_target(runner), RunReason::Done) << runner.message();
  EXPECT_TRUE(std::isnan(runner.block(5)(runner.block_size() - 1, 0)));  // recorded as not measured

  NoContactSensing empty;
  empty.inner.tube_present = false;  // the fingers close fully
  TaskRunner failing(empty, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  ASSERT_EQ(run_with_target(failing), RunReason::GraspFailed);
  EXPECT_EQ(failing.message(),
            "left grasp failed: no grasp point sensed and the gripper opening 0.0000 m is not the "
            "tube's 0.0400 m +- 0.0100 m after 1.00 s (closed on nothing, or still open)");
}

TEST(SupportPrimitive, WithoutAGraspPointALossIsSeenInTheGripperOpening) {
  SupportPrimitive support;
  ArmState s;
  s.pose = pose_at(0.5, 0.1, 0.2);
  s.grasp_point = std::numeric_limits<double>::quiet_NaN();
  s.gripper_opening = 0.038;  // on the tube, squeezed a little
  ASSERT_EQ(support.reset(s), Status::Ok);
  ArmCommand c;
  for (int i = 0; i < 500; ++i) ASSERT_EQ(support.step(s, 0.001, c), Status::Ok);
  EXPECT_FALSE(support.lost());
  s.gripper_opening = 0.0;  // slipped out: the fingers closed fully
  for (int i = 0; i < 95; ++i) support.step(s, 0.001, c);
  EXPECT_FALSE(support.lost());  // not yet loss_time = 0.1 s
  for (int i = 0; i < 10; ++i) support.step(s, 0.001, c);
  EXPECT_TRUE(support.lost());
  s.grasp_point = std::numeric_limits<double>::infinity();
  EXPECT_EQ(support.step(s, 0.001, c), Status::InvalidInput);
}

TEST(GripCheck, ToldHoldingFromClosedAndOpenAndRejectsAToleranceThatPassesAClosedGripper) {
  const GripCheck check;
  EXPECT_TRUE(check.holding(0.04));
  EXPECT_TRUE(check.holding(0.031));
  EXPECT_FALSE(check.holding(0.0));
  EXPECT_FALSE(check.holding(0.07));
  EXPECT_FALSE(check.holding(std::nan("")));
  GripCheck loose;
  loose.opening_tolerance = 0.04;
  EXPECT_THROW(loose.validate("X"), ParameterError);
  TaskRunnerParams params;
  params.grip_check.tube_diameter = -1.0;
  try {
    params.validate();
    FAIL();
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "TaskRunnerParams.grip_check.tube_diameter must be finite and > 0 m, got -1");
  }
}

TEST(TaskRunner, ANonFiniteStateIsARobotFaultAndThatCycleIsNotRecorded) {
  NoContactSensing robot;
  robot.nan_wrench_at = 0.5;
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  ASSERT_EQ(run_with_target(runner), RunReason::RobotFault);
  EXPECT_EQ(runner.message(),
            "non-finite state: the left arm's wrench is not finite at t = 0.500 s (that cycle is "
            "not recorded)");
  EXPECT_EQ(runner.block_size(), runner.cycles() - 1);
  EXPECT_NEAR(runner.last_time(), 0.499, 1e-12);
  EXPECT_EQ(runner.run(10), RunReason::RobotFault);  // sticky
}

// A robot whose step() throws (outside the contract: a Python robot's exception).
class ThrowingRobot : public FakeRobot {
 public:
  Status step() override {
    if (time() >= 0.2 - 1e-9) throw RobotError("RobotInterface.step() raised RuntimeError: boom");
    return FakeRobot::step();
  }
};

TEST(TaskRunner, AnExceptionOfTheRobotLeavesRunAndStopsTheRunner) {
  ThrowingRobot robot;
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.3, -0.3, 0.4)), params);
  EXPECT_THROW(runner.run(1000000), RobotError);
  EXPECT_NEAR(runner.last_time(), 0.2, 1e-12);
  EXPECT_EQ(runner.run(10), RunReason::RobotFault);
}

TEST(PerCycleAllocation, ThePacedRunnerWithoutGraspPointAndItsFaultPathNeverAllocate) {
  NoContactSensing robot;
  robot.nan_wrench_at = 6.0;  // after the grasp verified by the opening, while going to rest
  TaskRunnerParams params;
  params.block_capacity = 100000;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  CyclePacer pacer(1e-5, 1.0);  // 10 us period: paced, but quick
  RunReason r = RunReason::CyclesDone;
  std::int64_t allocations = 0;
  for (int pauses = 0; pauses < 3; ++pauses) {
    {
      dlomimic::testing::CountAllocations counter;
      r = runner.run(1000000, &pacer);
      allocations += counter.count();
    }
    if (r != RunReason::NeedGraspTarget) break;
    runner.set_grasp_target(runner.pending_grasp_arm(), pose_at(0.5, 0.1, 0.05));
    pacer.start();
  }
  EXPECT_EQ(r, RunReason::RobotFault) << runner.message();
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(pacer.timing().cycles, 2000);
}

}  // namespace
}  // namespace dlomimic

// ---- the force figures (issue 15): peaks per primitive kind, the internal force, the safety stop
#include "dlomimic/execution/force_stats.hpp"

namespace dlomimic {
namespace {

ArmState at_with_force(const Vector3& position, const Vector3& force) {
  ArmState s;
  s.pose << position, 1, 0, 0, 0;
  s.wrench.head<3>() = force;
  return s;
}

TEST(ForceStats, InternalForceIsHalfTheDifferenceAlongTheLinePositiveWhenPullingApart) {
  // Left hand at x = 0.3, right at x = -0.1: u = +x. A stretched tube pulls the left hand towards
  // the right (-x) and the right towards the left (+x) with 12 N: tension, f_int = +12 N. The
  // y components are across the line and do not count.
  const ArmState left = at_with_force({0.3, 0, 0}, {-12, 5, 0}), right = at_with_force({-0.1, 0, 0}, {12, -7, 0});
  EXPECT_NEAR(internal_force(left, right), 12.0, 1e-12);
  // Pushed together: the forces on the hands point away from each other.
  EXPECT_NEAR(internal_force(at_with_force({0.3, 0, 0}, {4, 0, 0}), at_with_force({-0.1, 0, 0}, {-6, 0, 0})), -5.0, 1e-12);
  // A common force on both (the tube's weight) is no internal force.
  EXPECT_NEAR(internal_force(at_with_force({0, 0.2, 0}, {0, 0, -9}), at_with_force({0, -0.2, 0}, {0, 0, -9})), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(internal_force(left, at_with_force({0.3, 0, 0}, {0, 0, 0}))));  // same point
}

TEST(ForceStats, PeaksPerKindAndTheLargestInternalForceWithItsSign) {
  ForceStats stats;
  EXPECT_TRUE(std::isnan(stats.peak(Arm::Left, Primitive::Grasp)));
  EXPECT_TRUE(std::isnan(stats.internal_peak()));
  const std::array<Primitive, 2> gi{Primitive::Grasp, Primitive::Idle}, sm{Primitive::Support, Primitive::Manipulate};
  stats.record(at_with_force({0.3, 0, 0}, {0, 0, 30}), at_with_force({-0.1, 0, 0}, {0, 4, 0}), gi, false, 1.0, 1);
  stats.record(at_with_force({0.3, 0, 0}, {0, 0, 20}), at_with_force({-0.1, 0, 0}, {0, 3, 0}), gi, false, 1.1, 1);
  // Both hold: tension of 10 N, then compression of 25 N (the larger |f_int|), then 5 N tension.
  stats.record(at_with_force({0.3, 0, 0}, {-10, 0, 0}), at_with_force({-0.1, 0, 0}, {10, 0, 0}), sm, true, 2.0, 2);
  stats.record(at_with_force({0.3, 0, 0}, {25, 0, 0}), at_with_force({-0.1, 0, 0}, {-25, 0, 0}), sm, true, 2.5, 2);
  stats.record(at_with_force({0.3, 0, 0}, {-5, 0, 0}), at_with_force({-0.1, 0, 0}, {5, 0, 0}), sm, true, 3.0, 3);
  // Not holding: a larger internal force does not count.
  stats.record(at_with_force({0.3, 0, 0}, {60, 0, 0}), at_with_force({-0.1, 0, 0}, {-60, 0, 0}), gi, false, 4.0, 4);
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Left, Primitive::Grasp), 60.0);
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Left, Primitive::Support), 25.0);
  EXPECT_TRUE(std::isnan(stats.peak(Arm::Left, Primitive::Manipulate)));
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Right, Primitive::Idle), 60.0);
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Right, Primitive::Manipulate), 25.0);
  EXPECT_DOUBLE_EQ(stats.internal_peak(), -25.0);
  EXPECT_DOUBLE_EQ(stats.internal_peak_time(), 2.5);
  EXPECT_EQ(stats.internal_peak_step(), 2);
}

// The FakeRobot with a known wrench per combined state (read from the runner: the state the cycle
// ran in) and, while both grippers hold the tube in step 2, a spring tube of stiffness k and rest
// length d0 between the hands.
class ForceRobot : public FakeRobot {
 public:
  Status step() override {
    const Status status = FakeRobot::step();
    const int step = runner->current_step();
    for (int a = 0; a < 2; ++a) state_[a].wrench.head<3>() = Vector3(0, 0, table[step][a]);
    if (step == 2 && state(Arm::Left).grasp_point > 0 && state(Arm::Right).grasp_point > 0) {
      const Vector3 d = state(Arm::Left).pose.head<3>() - state(Arm::Right).pose.head<3>();
      const Vector3 tension = k * (d.norm() - d0) * d.normalized();  // pulls the hands together
      state_[0].wrench.head<3>() = -tension;
      state_[1].wrench.head<3>() = tension;
    }
    if (stop_at > 0 && time() >= stop_at - 1e-9) {
      state_[1].wrench.head<3>() = Vector3(0, 95, 0);
      return Status::SafetyStop;
    }
    return status;
  }
  const TaskRunner* runner = nullptr;
  //! |f| [N] per step (0 I_l I_r, 1 G_l I_r, 2 S_l G_r, 3 I_l M_r), per arm.
  std::array<std::array<double, 2>, 4> table{{{3, 2}, {11, 7}, {23, 13}, {5, 31}}};
  double k = 500.0;   //!< [N/m]
  double d0 = 0.1;    //!< [m]
  double stop_at = -1.0;  //!< [s]: a safety stop from then on (right arm, 95 N)
};

TEST(TaskRunner, ReportsThePeakForceOfEachPrimitiveKindAndTheInternalForceOfTheSpringTube) {
  ForceRobot robot;
  robot.latch_grasp = true;
  TaskRunnerParams params;
  params.block_capacity = 200000;
  TaskRunner runner(robot, carry_plan(), params);
  robot.runner = &runner;
  ASSERT_EQ(run_with_target(runner), RunReason::Done) << runner.message();
  const ForceStats& stats = runner.force_stats();
  // Left: I in steps 0 and 3 (3, 5 N), G in 1 (11 N); S in 2: the spring's |tension| (below).
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Left, Primitive::Idle), 5.0);
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Left, Primitive::Grasp), 11.0);
  EXPECT_TRUE(std::isnan(stats.peak(Arm::Left, Primitive::Manipulate)));
  // Right: I in steps 0 and 1 (2, 7 N), G in 2 (13 N before it holds), M in 3 (31 N).
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Right, Primitive::Idle), 7.0);
  EXPECT_DOUBLE_EQ(stats.peak(Arm::Right, Primitive::Manipulate), 31.0);
  EXPECT_TRUE(std::isnan(stats.peak(Arm::Right, Primitive::Support)));
  // Step 2 ends with both hands still: the spring's tension from the recorded hand positions.
  int last = -1;
  for (int i = 0; i < runner.block_size(); ++i) if (runner.block(15)(i, 0) == 2.0) last = i;
  ASSERT_GE(last, 0);
  const RecordingBlock& recorded = runner.recording();
  const double d = (recorded.stream("left/pose").row(last).head<3>() -
                    recorded.stream("right/pose").row(last).head<3>()).norm();
  const double tension = robot.k * (d - robot.d0);
  ASSERT_GT(tension, 1.0);  // stretched: the hands are about 0.2 m apart
  EXPECT_NEAR(stats.internal_peak(), tension, 1e-9);  // + = pulling the tube apart
  EXPECT_EQ(stats.internal_peak_step(), 2);
  // The spring pulls from the close on, but the right hand holds only once its grasp is verified,
  // close_time after the close command: the first internal force counted is then.
  double close = NAN;
  for (int i = 0; i < runner.block_size() && std::isnan(close); ++i) {
    if (runner.block(15)(i, 0) == 2.0 && recorded.stream("right/gripper_command")(i, 0) > 0.0) {
      close = recorded.stream("t")(i, 0);
    }
  }
  EXPECT_NEAR(stats.internal_peak_time(), close + params.grasp.close_time, 2.5e-3);
  EXPECT_NEAR(stats.peak(Arm::Left, Primitive::Support), std::max(23.0, tension), 1e-9);
  EXPECT_NEAR(stats.peak(Arm::Right, Primitive::Grasp), std::max(13.0, tension), 1e-9);
  EXPECT_EQ(runner.safety_stop().step, -1);

  // Compressed (rest length longer than the hands' distance): the sign flips.
  ForceRobot pushing;
  pushing.latch_grasp = true;
  pushing.d0 = 0.6;
  TaskRunner compressed(pushing, carry_plan(), params);
  pushing.runner = &compressed;
  ASSERT_EQ(run_with_target(compressed), RunReason::Done) << compressed.message();
  EXPECT_NEAR(compressed.force_stats().internal_peak(), pushing.k * (d - pushing.d0), 1e-9);
  EXPECT_LT(compressed.force_stats().internal_peak(), 0.0);
}

TEST(TaskRunner, ASafetyStopIsLocatedByStateArmForceAndTime) {
  ForceRobot robot;
  robot.latch_grasp = true;
  robot.stop_at = 0.5;  // in step 1 (G_l I_r), after the left grasp's look began
  TaskRunnerParams params;
  params.block_capacity = 200000;
  TaskRunner runner(robot, carry_plan(), params);
  robot.runner = &runner;
  ASSERT_EQ(run_with_target(runner), RunReason::SafetyStop);
  const SafetyStopSite& site = runner.safety_stop();
  EXPECT_EQ(site.step, 1);
  EXPECT_EQ(site.arm, Arm::Right);
  EXPECT_DOUBLE_EQ(site.force, 95.0);
  EXPECT_NEAR(site.time, 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(runner.force_stats().peak(Arm::Right, Primitive::Idle), 95.0);  // the stop is recorded
}

}  // namespace
}  // namespace dlomimic

// ---- compliant bimanual phases (issue 15, item 2): re-grasp retries
namespace dlomimic {
namespace {

TEST(TaskRunner, AFailedGraspBacksOffLooksAgainAndRetriesAtMostGraspRetriesTimes) {
  FakeRobot robot;
  robot.tube_present = false;  // the first grasp closes on nothing
  TaskRunnerParams params;
  params.block_capacity = 200000;
  params.grasp_retries = 2;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  std::int64_t allocations = 0;
  const auto run = [&] {
    dlomimic::testing::CountAllocations counter;
    const RunReason r = runner.run(1000000);
    allocations += counter.count();
    return r;
  };
  ASSERT_EQ(run(), RunReason::NeedGraspTarget);
  EXPECT_EQ(runner.grasp_attempt(), 0);
  ASSERT_EQ(runner.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05)), Status::Ok);
  ASSERT_EQ(run(), RunReason::NeedGraspTarget) << runner.message();  // the re-look
  EXPECT_EQ(runner.grasp_attempt(), 1);
  EXPECT_EQ(runner.current_step(), 1);
  EXPECT_NE(std::string(runner.last_grasp_failure()).find("left grasp failed: the gripper closed on nothing"),
            std::string::npos) << runner.last_grasp_failure();
  // Backed off: gripper open, at the failed grasp pose raised by retry_backoff and moved by
  // look_offset (left arm: y as given).
  const Vector3 back = Vector3(0.5, 0.1, 0.05) + params.look_offset + Vector3(0, 0, params.retry_backoff);
  EXPECT_TRUE(robot.state(Arm::Left).pose.head<3>().isApprox(back, 1e-9)) << robot.state(Arm::Left).pose.transpose();
  EXPECT_EQ(robot.state(Arm::Left).gripper_command, 0.0);
  // The tube is there now: the retry grasps it and the plan ends.
  robot.tube_present = true;
  ASSERT_EQ(runner.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05)), Status::Ok);
  ASSERT_EQ(run(), RunReason::Done) << runner.message();
  EXPECT_EQ(runner.grasp_attempt(), 0);  // the next state starts afresh
  EXPECT_EQ(allocations, 0);

  // Never there: the first try and two retries fail, then the run stops naming the grasp.
  FakeRobot empty;
  empty.tube_present = false;
  TaskRunner failing(empty, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  int looks = 0;
  RunReason r = failing.run(1000000);
  while (r == RunReason::NeedGraspTarget && looks < 10) {
    ++looks;
    failing.set_grasp_target(Arm::Left, pose_at(0.5, 0.1, 0.05));
    r = failing.run(1000000);
  }
  EXPECT_EQ(r, RunReason::GraspFailed);
  EXPECT_EQ(looks, 3);
  EXPECT_EQ(failing.message().rfind("left grasp failed: the gripper closed on nothing", 0), 0u) << failing.message();
}

TEST(TaskRunnerParams, RejectsNegativeGraspRetries) {
  TaskRunnerParams params;
  params.grasp_retries = -1;
  EXPECT_THROW(params.validate(), ParameterError);
  params.grasp_retries = 0;
  params.retry_backoff = -0.01;
  EXPECT_THROW(params.validate(), ParameterError);
}

}  // namespace
}  // namespace dlomimic

// ---- compliant bimanual phases: the force-limited grasp descent
namespace dlomimic {
namespace {

// The FakeRobot above a springy table: below z = 0.058 m the hand is pushed up with 2000 N/m.
class TableRobot : public FakeRobot {
 public:
  Status step() override {
    const Status status = FakeRobot::step();
    for (auto& s : state_) s.wrench[2] = 2000.0 * std::max(0.0, 0.058 - s.pose[2]);
    return status;
  }
};

// Runs a Grasp to the tube at z = 0.05 m on the table robot; returns the z it closed at.
double closing_height(double contact_force, GraspMotion* out = nullptr) {
  TableRobot robot;
  GraspMotionParams params;
  params.contact_force = contact_force;
  GraspMotion grasp(params);
  Vector7 down = pose_at(0.5, 0.1, 0.05);  // fingers down: the approach axis (tool z) is world -z
  down.tail<4>() << 0, 1, 0, 0;
  EXPECT_EQ(grasp.reset(robot.state(Arm::Left), down, 0.25), Status::Ok);
  ArmCommand c;
  double closed_at = NAN, previous_force = 0.0;
  for (int i = 0; i < 20000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    if (grasp.phase() == GraspMotion::Phase::Close && std::isnan(closed_at)) {
      closed_at = c.pose[2];
      // It closed in the first cycle whose measured force exceeded the limit.
      const double force = robot.state(Arm::Left).wrench.head<3>().norm();
      if (contact_force > 0.0) {
        EXPECT_GT(force, contact_force);
        EXPECT_LE(previous_force, contact_force);
      }
    }
    previous_force = robot.state(Arm::Left).wrench.head<3>().norm();
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
  }
  EXPECT_TRUE(grasp.finished()) << grasp.failure();
  if (out != nullptr) *out = grasp;
  return closed_at;
}

TEST(GraspMotion, AForceLimitedDescentClosesWhereTheMeasuredForceExceedsTheContactForce) {
  // Off (the paper's position control): down to the grasp pose, 16 N into the table.
  EXPECT_NEAR(closing_height(0.0), 0.05, 1e-12);
  // 12 N: the descent stops 6 mm into the springy table, 2 mm above the grasp pose (12 N /
  // 2000 N/m below 0.058 m) within a cycle's motion, and closes there: the tube is still between
  // the fingers (within the fake's 5 mm), so the grasp is verified.
  GraspMotion grasp;
  const double z = closing_height(12.0, &grasp);
  EXPECT_LT(z, 0.052);         // the first cycle past 12 N
  EXPECT_GT(z, 0.052 - 2e-4);  // less than a cycle's descent beyond it
  EXPECT_TRUE(grasp.stopped_on_contact());
  EXPECT_NEAR(grasp.contact_offset(), z - 0.05, 1e-12);  // short of the grasp pose along the approach
  GraspMotionParams bad;
  bad.contact_force = -1.0;
  EXPECT_THROW(bad.validate(), ParameterError);
}

// A kinematic hand descending onto a stiff floor (1e5 N/m, `floor` above the grasp pose at
// z = 0.05 m): the largest |f| of the whole Grasp (descent, close, verify, lift).
double peak_on_a_stiff_floor(double contact_force, double floor) {
  struct StiffFloor : FakeRobot {
    double top = 0.0;
    Status step() override {
      const Status status = FakeRobot::step();
      for (auto& s : state_) s.wrench[2] = 1e5 * std::max(0.0, top - s.pose[2]);
      return status;
    }
  } robot;
  robot.top = 0.05 + floor;
  robot.tube_position = Vector3(0.5, 0.1, 0.05 + floor);  // the fingers find the tube where they stop
  robot.latch_grasp = true;
  GraspMotionParams params;
  params.contact_force = contact_force;
  params.tolerance = 1.0;
  GraspMotion grasp(params);
  Vector7 down = pose_at(0.5, 0.1, 0.05);
  down.tail<4>() << 0, 1, 0, 0;  // the approach axis (tool z) is world -z
  EXPECT_EQ(grasp.reset(robot.state(Arm::Left), down, 0.25), Status::Ok);
  ArmCommand c;
  double peak = 0.0;
  for (int i = 0; i < 20000 && !grasp.failed() && !grasp.finished(); ++i) {
    grasp.step(robot.state(Arm::Left), 0.001, c);
    robot.command_pose(Arm::Left, c.pose);
    robot.command_gripper(Arm::Left, c.gripper);
    robot.step();
    peak = std::max(peak, robot.state(Arm::Left).wrench.head<3>().norm());
  }
  return peak;
}

TEST(GraspMotion, OnAStiffFloorTheForceLimitedStopIsTheContactForcePlusOneCyclesIncrease) {
  // Issue 15 item 2 asked whether the descent should run under admittance: the position-
  // controlled stop already bounds the force by the contact force plus what one cycle of the
  // descent adds, k v dt, at most k v_max dt with the minimum-jerk peak speed v_max = 1.875 x
  // 0.08 m / 0.667 s = 0.225 m/s: 22.5 N on this floor. (An admittance's mass m meeting the floor
  // at v would add about v sqrt(m k) instead: docs/execution.md, tools/grasp_descent_forces.py.)
  const GraspMotionParams defaults;
  const double duration = std::max(defaults.motion.min_duration, defaults.approach / defaults.motion.speed);
  const double increase = 1e5 * 1.875 * defaults.approach / duration * 0.001;
  for (double floor : {0.005, 0.01, 0.02, 0.04}) {
    const double peak = peak_on_a_stiff_floor(15.0, floor);
    EXPECT_GT(peak, 15.0) << floor;
    EXPECT_LE(peak, 15.0 + increase) << floor;
    EXPECT_GT(peak_on_a_stiff_floor(0.0, floor), 1e5 * floor - 1e-6) << floor;  // off: pushed to the grasp pose
  }
  EXPECT_LT(peak_on_a_stiff_floor(15.0, 0.005), 15.0 + 0.5 * increase);  // touched late, slowly
}

}  // namespace
}  // namespace dlomimic

// ---- compliant bimanual phases: the internal-force band of a Support (internal_force_regulator.hpp)
#include <algorithm>

namespace dlomimic {
namespace {

// The FakeRobot whose grippers hold the tube whenever closed (grasp point tube_arc). While both
// hold it, the tube is a spring of stiffness k and rest length d0 between the hands: the tension
// T = k (|p_l - p_r| - d0) pulls each hand towards the other.
class SpringTubeRobot : public FakeRobot {
 public:
  Status step() override {
    const Status status = FakeRobot::step();
    for (auto& s : state_) s.grasp_point = s.gripper_command > 0.0 ? tube_arc : 0.0;
    if (state_[0].gripper_command > 0.0 && state_[1].gripper_command > 0.0) {
      const Vector3 d = state_[0].pose.head<3>() - state_[1].pose.head<3>();
      const Vector3 tension = k * (d.norm() - d0) * d.normalized();
      state_[0].wrench.head<3>() = -tension;
      state_[1].wrench.head<3>() = tension;
    }
    return status;
  }

  double k = 5000.0;  //!< [N/m]
  double d0 = 0.2;    //!< [m]: the hands' distance when the right one closes
};

// The left grasps the tube at (0.5, 0.1, 0.05) and supports it (holding still) while the right
// grasps it 0.2 m away and carries it as demonstrated by (0.15, -0.02, 0): the hands end 0.266 m
// apart, the spring stretched by 66 mm (331 N), unless the Support yields.
TaskPlan hand_over_plan() {
  TaskPlan plan;
  Trajectory::Poses poses(301, 7);
  for (int i = 0; i <= 300; ++i) poses.row(i) = pose_at(0.65, -0.12, 0.05).transpose();
  plan.chunks.emplace_back(poses, Eigen::MatrixXd::Zero(301, 6), 0.001);
  const IdleSpec il{pose_at(0.4, 0.1, 0.3)}, ir{pose_at(0.4, -0.1, 0.3)};
  const GraspSpec gl{pose_at(0.5, 0.1, 0.05), 0.25};
  const GraspSpec gr{pose_at(0.5, -0.1, 0.05), 0.25, pose_at(0.65, -0.12, 0.05)};
  plan.steps = {{0, 1, il, ir}, {1, 2, gl, ir}, {2, 3, SupportSpec{}, gr}, {3, 4, il, ManipulateSpec{0}}};
  return plan;
}

struct HandOver {
  std::vector<double> f_int;  // per recorded cycle of step 2 while both grippers are closed [N]
  Vector3 left_end;           // left hand at the end of step 2
  double offset_end = NAN;    // the regulator's d then [m]
  double offset_peak = NAN;   // [m]
  std::int64_t allocations = 0;
};

HandOver hand_over(bool regulate) {
  SpringTubeRobot robot;
  TaskRunnerParams params;
  params.block_capacity = 400000;
  params.grasp.motion.speed = 0.05;  // a 3 s carry: the stretch rate stays below max_speed
  params.internal_force_band.enabled = regulate;
  TaskRunner runner(robot, hand_over_plan(), params);
  HandOver out;
  RunReason r = RunReason::CyclesDone;
  for (int pauses = 0; pauses < 4; ++pauses) {
    {
      dlomimic::testing::CountAllocations counter;
      r = runner.run(1000000);
      out.allocations += counter.count();
    }
    if (r != RunReason::NeedGraspTarget) break;
    const Arm arm = runner.pending_grasp_arm();
    EXPECT_EQ(runner.set_grasp_target(arm, arm == Arm::Left ? pose_at(0.5, 0.1, 0.05) : pose_at(0.5, -0.1, 0.05)),
              Status::Ok);
  }
  EXPECT_EQ(r, RunReason::Done) << runner.message();
  const RecordingBlock& rec = runner.recording();
  for (int i = 0; i < runner.block_size(); ++i) {
    if (rec.stream("step")(i, 0) != 2.0) continue;
    ArmState left, right;
    left.pose = rec.stream("left/pose").row(i).transpose();
    right.pose = rec.stream("right/pose").row(i).transpose();
    left.wrench = rec.stream("left/wrench").row(i).transpose();
    right.wrench = rec.stream("right/wrench").row(i).transpose();
    out.left_end = left.pose.head<3>();
    if (rec.stream("left/gripper_command")(i, 0) > 0 && rec.stream("right/gripper_command")(i, 0) > 0) {
      out.f_int.push_back(internal_force(left, right));
    }
  }
  out.offset_peak = runner.internal_force_regulator().peak_offset();
  // The regulator was reset when the next state's primitives started; its d at the end of step 2
  // is how far the left hand went from its grasp pose (recorded).
  out.offset_end = (out.left_end - Vector3(0.5, 0.1, 0.05)).norm();
  return out;
}

TEST(TaskRunner, OffTheSupportHoldsStillAndTheCarryStretchesTheSpringTube) {
  const HandOver off = hand_over(false);
  ASSERT_FALSE(off.f_int.empty());
  // The paper's Support: the left hand never moves, the tension ends at k (0.266 - 0.2) = 331 N.
  EXPECT_TRUE(off.left_end.isApprox(Vector3(0.5, 0.1, 0.05), 1e-12)) << off.left_end.transpose();
  const double stretched = 5000.0 * (std::hypot(0.15, 0.22) - 0.2);
  EXPECT_NEAR(off.f_int.back(), stretched, 1e-6);
  EXPECT_EQ(off.offset_peak, 0.0);
  EXPECT_EQ(off.allocations, 0);
}

TEST(TaskRunner, AnInternalForceBandMakesTheSupportYieldToTheHandOverCarry) {
  const HandOver off = hand_over(false);
  const HandOver on = hand_over(true);
  const InternalForceBand band;  // the defaults: [-10, 10] N, 0.005 m/(N s), 0.1 m, 0.1 m/s
  const double k = 5000.0;
  ASSERT_FALSE(on.f_int.empty());
  EXPECT_EQ(on.allocations, 0);
  // The carry stretches the tube at most at r_max [m/s] (from the unregulated run: f = k stretch);
  // a first-order loop following a stretch of rate <= r_max stays within r_max / gain beyond the
  // band: e' = -gain k e + k r  =>  e <= r_max / gain.
  double r_max = 0.0;
  for (std::size_t i = 1; i < off.f_int.size(); ++i) r_max = std::max(r_max, (off.f_int[i] - off.f_int[i - 1]) / (k * 0.001));
  ASSERT_GT(r_max, 0.01);
  ASSERT_LT(r_max, band.max_speed);  // so the rate limit does not act
  const double peak = *std::max_element(on.f_int.begin(), on.f_int.end());
  EXPECT_GT(peak, band.upper);
  EXPECT_LE(peak, band.upper + 1.02 * r_max / band.gain);
  EXPECT_LT(peak, 0.1 * off.f_int.back());  // against 331 N without
  // The carry ends at rest: the tension settles on the band's edge and the Support has yielded by
  // Hooke's law, d = (f_unregulated - f_edge) / k, towards the right hand.
  EXPECT_NEAR(on.f_int.back(), band.upper, 0.5);
  EXPECT_NEAR(on.offset_end, (off.f_int.back() - on.f_int.back()) / k, 2e-4);
  EXPECT_NEAR(on.offset_peak, on.offset_end, 1e-9);  // tension only: d never decreased
  EXPECT_LT(on.offset_peak, band.max_offset);
}

}  // namespace
}  // namespace dlomimic

namespace dlomimic {
namespace {

// The reference registration: the tube (and the testbed) moved by delta in the base frame, as a
// base error moves them; the grasp target is where the tube really is.
struct Registered {
  std::vector<Vector3> m_commands;  // the left arm's recorded poses during M (step 2)
  Vector3 offset = Vector3::Constant(NAN);
  double first_error = NAN;         // |e| of the haptic primitive's first step [m]
  Vector7 last_pose_d;
};

Registered registered_run(bool registration, bool replay, const Vector3& delta) {
  FakeRobot robot;
  robot.tube_position += delta;
  TaskRunnerParams params;
  params.block_capacity = 1000000;
  params.replay = replay;
  params.register_references = registration;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  EXPECT_EQ(runner.run(1000000), RunReason::NeedGraspTarget);
  Vector7 target = pose_at(0.5, 0.1, 0.05);
  target.head<3>() += delta;
  EXPECT_EQ(runner.set_grasp_target(Arm::Left, target), Status::Ok);
  EXPECT_EQ(runner.run(2000000), RunReason::Done) << runner.message();
  Registered out;
  for (int i = 0; i < runner.block_size(); ++i) {
    if (runner.block(15)(i, 0) == 2.0) out.m_commands.push_back(runner.block(1).row(i).head<3>());
  }
  out.offset = runner.reference_offset();
  EXPECT_TRUE(runner.grasp_offset(Arm::Left).isApprox(delta, 1e-12));  // measured either way
  EXPECT_TRUE(runner.grasp_offset(Arm::Right).isZero());                // never grasped
  if (!replay && runner.haptic(0).log_size() > 0) out.first_error = runner.haptic(0).log()(0, HapticPrimitive::kENorm);
  out.last_pose_d = runner.haptic(0).pose_d();
  return out;
}

TEST(TaskRunner, RegisteredReplayFollowsTheReferenceMovedByTheGraspOffset) {
  const Vector3 delta(0.02, -0.01, 0.0);
  const Registered on = registered_run(true, true, delta);
  const Registered off = registered_run(false, true, delta);
  EXPECT_TRUE(on.offset.isApprox(delta, 1e-12)) << on.offset.transpose();
  EXPECT_TRUE(off.offset.isZero());
  ASSERT_EQ(on.m_commands.size(), 300u);
  ASSERT_EQ(off.m_commands.size(), 300u);
  for (std::size_t k = 0; k < on.m_commands.size(); ++k) {
    const Vector3 reference(0.5, 0.1 + 0.1 * static_cast<double>(k) / 300.0, 0.05);
    ASSERT_TRUE(on.m_commands[k].isApprox(reference + delta, 1e-9)) << k << ": " << on.m_commands[k].transpose();
    ASSERT_TRUE(off.m_commands[k].isApprox(reference, 1e-9)) << k;
  }
}

TEST(TaskRunner, RegisteredHapticReferenceStartsWhereTheArmGraspedAndEndsMovedByTheOffset) {
  const Vector3 delta(0.02, -0.01, 0.0);
  const Registered on = registered_run(true, false, delta);
  const Registered off = registered_run(false, false, delta);
  // The arm starts M at the vision-based grasp pose = demonstrated grasp + delta: with the
  // registration the admittance starts on its reference, without it off by |delta|.
  EXPECT_NEAR(on.first_error, 0.0, 1e-9);
  EXPECT_NEAR(off.first_error, delta.norm(), 1e-6);
  // The last step samples the reference within one increment of its end (0.1 m / 300 samples).
  EXPECT_LT((on.last_pose_d.head<3>() - Vector3(0.5, 0.2, 0.05) - delta).norm(), 1e-3 / 3.0) << on.last_pose_d.transpose();
  EXPECT_LT((off.last_pose_d.head<3>() - Vector3(0.5, 0.2, 0.05)).norm(), 1e-3 / 3.0) << off.last_pose_d.transpose();
}

TEST(TaskRunner, TheRegistrationIsTheHorizontalOffsetOfThePlansFirstGrasp) {
  FakeRobot robot;
  robot.latch_grasp = true;
  TaskRunnerParams params;
  params.block_capacity = 200000;
  params.register_references = true;
  TaskRunner runner(robot, carry_plan(), params);  // G_l (demo at 0.49, 0.12), then G_r (0.5, 0.1), M_r
  const Vector3 tube(0.5, 0.1, 0.05);
  const std::array<Vector3, 2> targets{tube + Vector3(0, 0, 0.002), tube + Vector3(0.003, 0.0, 0.0)};
  RunReason r = runner.run(1000000);
  for (int grasps = 0; r == RunReason::NeedGraspTarget && grasps < 3; ++grasps) {
    const Arm arm = runner.pending_grasp_arm();
    Vector7 target = pose_at(0, 0, 0);
    target.head<3>() = targets[static_cast<std::size_t>(arm)];
    EXPECT_EQ(runner.set_grasp_target(arm, target), Status::Ok);
    r = runner.run(1000000);
  }
  ASSERT_EQ(r, RunReason::Done) << runner.message();
  // Both grasps are measured; the registration is the first one's (the left's), without its height.
  const Vector3 left = targets[0] - Vector3(0.49, 0.12, 0.05), right = targets[1] - tube;
  EXPECT_TRUE(runner.grasp_offset(Arm::Left).isApprox(left, 1e-12));
  EXPECT_TRUE(runner.grasp_offset(Arm::Right).isApprox(right, 1e-12));
  const Vector3 expected(left.x(), left.y(), 0.0);
  EXPECT_TRUE(runner.reference_offset().isApprox(expected, 1e-12)) << runner.reference_offset().transpose();
  EXPECT_TRUE(runner.haptic(0).reference_offset().isApprox(expected, 1e-12));  // the right arm's M
}

TEST(TaskRunner, ARetryOfTheFirstGraspReplacesItsRegistrationOffset) {
  FakeRobot robot;
  robot.tube_present = false;  // the first try closes on nothing
  TaskRunnerParams params;
  params.block_capacity = 200000;
  params.grasp_retries = 1;
  params.register_references = true;
  TaskRunner runner(robot, grasp_and_move_plan(pose_at(0.4, 0, 0.3), pose_at(0.4, -0.3, 0.3)), params);
  ASSERT_EQ(runner.run(1000000), RunReason::NeedGraspTarget);
  ASSERT_EQ(runner.set_grasp_target(Arm::Left, pose_at(0.52, 0.1, 0.05)), Status::Ok);  // a wrong look
  ASSERT_EQ(runner.run(1000000), RunReason::NeedGraspTarget) << runner.message();
  EXPECT_TRUE(runner.reference_offset().isApprox(Vector3(0.02, 0, 0), 1e-12));
  robot.tube_present = true;
  ASSERT_EQ(runner.set_grasp_target(Arm::Left, pose_at(0.501, 0.098, 0.05)), Status::Ok);  // the good one
  ASSERT_EQ(runner.run(1000000), RunReason::Done) << runner.message();
  EXPECT_TRUE(runner.reference_offset().isApprox(Vector3(0.001, -0.002, 0), 1e-9)) << runner.reference_offset().transpose();
  EXPECT_TRUE(runner.haptic(0).reference_offset().isApprox(Vector3(0.001, -0.002, 0), 1e-9));
}

TEST(RunReason, EveryReasonHasANameOfItsOwn) {
  // The names are the Python members' (dlomimic.RunReason) and the recorded text.
  std::set<std::string> names;
  const int last = static_cast<int>(RunReason::Interrupted);
  for (int i = 0; i <= last; ++i) {
    const std::string name = to_string(static_cast<RunReason>(i));
    EXPECT_NE(name, "?") << i;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(last + 1));
  EXPECT_STREQ(to_string(RunReason::Done), "done");
  EXPECT_STREQ(to_string(RunReason::MarkerNotFound), "marker_not_found");
}

}  // namespace
}  // namespace dlomimic
