#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "dlomimic/sim/scene.hpp"
#include "dlomimic/sim/scene_facts.hpp"
#include "dlomimic/sim/simulator.hpp"

using namespace dlomimic;
using namespace dlomimic::sim;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string error_of(const SceneParams& p) {
  try {
    generate_mjcf(p);
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}

// Independent forward kinematics of the S-R-S chain from the KUKA LWR's published geometry: axes
// z, y, z, -y, z, y, z; shoulder 0.31, elbow 0.40, wrist 0.39 from the previous, flange 0.078 and
// the TCP 0.12 beyond the flange; the left arm hangs from (0.15, 0.25, 1.76) in the base frame with
// its z axis pointing down (rotation by pi about x).
Vector3 lwr_tcp(const Vector7d& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Vector3(0.15, 0.25, 1.76));
  T.rotate(Eigen::AngleAxisd(kPi, Vector3::UnitX()));
  const Vector3 axes[7] = {Vector3::UnitZ(), Vector3::UnitY(), Vector3::UnitZ(), -Vector3::UnitY(),
                           Vector3::UnitZ(), Vector3::UnitY(), Vector3::UnitZ()};
  const double before[7] = {0.0, 0.31, 0.20, 0.20, 0.19, 0.20, 0.0};
  for (int i = 0; i < 7; ++i) {
    T.translate(Vector3(0, 0, before[i]));
    T.rotate(Eigen::AngleAxisd(q[i], axes[i]));
  }
  T.translate(Vector3(0, 0, 0.078 + 0.12));
  return T.translation();
}

}  // namespace

TEST(Scene, NamedLayoutsPlaceTheConstraints) {
  ASSERT_EQ(constraint_layout_names(), (std::vector<std::string>{"offset", "inline"}));
  const auto offset = constraint_layout("offset");
  const auto defaults = SceneParams().constraints;
  ASSERT_EQ(offset.size(), 2u);
  ASSERT_EQ(defaults.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(defaults[i].x, offset[i].x);
    EXPECT_EQ(defaults[i].y, offset[i].y);
    EXPECT_EQ(defaults[i].yaw, offset[i].yaw);
  }
  // c2 across the tube's direction (walls along y) by more than the gap; inline: on c1's line.
  EXPECT_GT(std::abs(offset[1].x - offset[0].x), SceneParams().wall_gap);
  const auto in_line = constraint_layout("inline");
  EXPECT_EQ(in_line[0].x, in_line[1].x);
  EXPECT_EQ(in_line[1].y, 0.25);
  try {
    constraint_layout("straight");
    FAIL() << "no error";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "unknown constraint layout 'straight'; valid layouts are 'offset', 'inline'");
  }
}

TEST(Scene, DefaultCompilesWithThePapersFacts) {
  Simulator sim;
  const SceneFacts f = scene_facts(sim);
  EXPECT_DOUBLE_EQ(f.timestep, 0.001);
  EXPECT_NEAR(f.tube_mass, 1.25, 1e-12);
  EXPECT_NEAR(f.tube_length, 1.25, 1e-12);
  EXPECT_NEAR(f.tube_radius, 0.02, 1e-12);
  EXPECT_GE(f.tube_segments, 20);
  EXPECT_NEAR(f.tube_bending_stiffness, SceneParams().tube_bending_stiffness, 1e-12);
  ASSERT_EQ(f.constraints.size(), 2u);
  for (const auto& c : f.constraints) {
    EXPECT_NEAR(c.wall_gap, 0.05, 1e-12) << c.name;
    EXPECT_NEAR(c.wall_height, 0.10, 1e-12) << c.name;
    EXPECT_NEAR(c.wall_length, 0.12, 1e-12) << c.name;
  }
  EXPECT_EQ(f.arm_dof[0], 7);
  EXPECT_EQ(f.arm_dof[1], 7);
  // Kinect-like: 640x480, 43 deg vertical field of view -> fy = 240 / tan(21.5 deg).
  EXPECT_EQ(f.camera.width, 640);
  EXPECT_EQ(f.camera.height, 480);
  EXPECT_NEAR(f.camera.fy, 240.0 / std::tan(21.5 * kPi / 180.0), 1e-9);
  // Pixel centres at integer coordinates (OpenCV, the Renderer): cx = (W-1)/2, cy = (H-1)/2.
  EXPECT_NEAR(f.camera.cx, 319.5, 1e-12);
  EXPECT_NEAR(f.camera.cy, 239.5, 1e-12);
  ASSERT_EQ(f.marker_arc_lengths.size(), SceneParams().markers.size());
  for (size_t i = 0; i < f.marker_arc_lengths.size(); ++i) {
    EXPECT_NEAR(f.marker_arc_lengths[i], SceneParams().markers[i].arc_length, 1e-12);
  }
}

TEST(Scene, ValidationNamesTheField) {
  SceneParams p;
  p.tube_segments = 10;
  EXPECT_EQ(error_of(p), "SceneParams.tube_segments must be in [20, 200], got 10");
  p = SceneParams();
  p.markers[1].arc_length = 1.3;
  EXPECT_EQ(error_of(p), "SceneParams.markers[1].arc_length must be in [marker_width / 2, "
                         "tube_length - marker_width / 2] m, got 1.3");
  p = SceneParams();
  p.wall_gap = std::nan("");
  EXPECT_EQ(error_of(p), "SceneParams.wall_gap must be > 0 m, got nan");
  p = SceneParams();
  p.gripper_stroke = 0.015;
  EXPECT_EQ(error_of(p), "SceneParams.gripper_stroke must be in (tube_radius, 0.1] m (the tube must fit), got 0.015");
}

TEST(Scene, EndEffectorMatchesIndependentLwrKinematics) {
  Simulator sim;
  const Vector7d home = Eigen::Map<const Vector7d>(home_posture(true).data());
  EXPECT_LT((sim.ee_pose(Arm::Left).head<3>() - lwr_tcp(home)).norm(), 1e-9);
  // Other postures: set the joints directly (kinematics only).
  const Vector7d q = (Vector7d() << 0.3, -0.4, 0.5, -1.2, 0.7, 0.9, -0.6).finished();
  const mjModel* m = sim.model();
  for (int i = 0; i < 7; ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, ("left/joint" + std::to_string(i + 1)).c_str());
    sim.data()->qpos[m->jnt_qposadr[j]] = q[i];
  }
  mj_forward(m, sim.data());
  EXPECT_LT((sim.ee_pose(Arm::Left).head<3>() - lwr_tcp(q)).norm(), 1e-9);
}

TEST(Simulator, WrenchIsZeroAtRestAndReadsAnAppliedForce) {
  Simulator sim;
  ASSERT_EQ(sim.step(300), Status::Ok);
  for (Arm arm : kArms) EXPECT_LT(sim.wrench(arm).head<3>().norm(), 0.5) << to_string(arm);
  // A known force on the gripper body (at its centre of mass): the sensor must read it, and the
  // torque about the end-effector point (c - p_ee) x f, once the arm has settled.
  const mjModel* m = sim.model();
  const int gripper = mj_name2id(m, mjOBJ_BODY, "left/gripper");
  const Vector3 f(3.0, -2.0, 5.0);
  for (int k = 0; k < 3; ++k) sim.data()->xfrc_applied[6 * gripper + k] = f[k];
  ASSERT_EQ(sim.step(1500), Status::Ok);
  const Vector6 w = sim.wrench(Arm::Left);
  const int ee = mj_name2id(m, mjOBJ_SITE, "left/ee");
  const Vector3 lever = Vector3(sim.data()->xipos + 3 * gripper) - Vector3(sim.data()->site_xpos + 3 * ee);
  // Base frame = world frame rotated by base_yaw = 0 in the default scene.
  EXPECT_LT((w.head<3>() - f).norm(), 0.05) << w.transpose();
  EXPECT_LT((w.tail<3>() - lever.cross(f)).norm(), 0.01) << w.transpose();
}

TEST(Simulator, SaveRestoreReplaysBitForBit) {
  Simulator sim;
  sim.set_wrench_noise(0.2, 0.01, 7);
  sim.set_gripper(Arm::Right, 40.0);
  ASSERT_EQ(sim.step(50), Status::Ok);
  const SimState saved = sim.save();
  Vector7d q = sim.joint_targets(Arm::Left);
  q[1] += 0.05;
  sim.set_joint_targets(Arm::Left, q);
  ASSERT_EQ(sim.step(200), Status::Ok);
  const auto tube1 = sim.tube_centerline();
  const Vector7d q1 = sim.joint_positions(Arm::Left);
  const Vector6 w1 = sim.wrench(Arm::Left);
  sim.restore(saved);
  sim.set_joint_targets(Arm::Left, q);
  ASSERT_EQ(sim.step(200), Status::Ok);
  EXPECT_TRUE((sim.tube_centerline().array() == tube1.array()).all());
  EXPECT_TRUE((sim.joint_positions(Arm::Left).array() == q1.array()).all());
  EXPECT_TRUE((sim.wrench(Arm::Left).array() == w1.array()).all());
}

TEST(Simulator, PhysicsWarningFaultsUntilReset) {
  Simulator sim;
  ASSERT_EQ(sim.step(10), Status::Ok);
  sim.data()->qpos[0] = std::nan("");
  long allocations = 0;
  {
    dlomimic::testing::CountAllocations counter;  // the failing step does not allocate either
    EXPECT_EQ(sim.step(5), Status::PhysicsError);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_NE(sim.fault().find("MuJoCo warning at t = 0.0100 s: bad number in qpos (mjWARN_BADQPOS)"),
            std::string::npos)
      << sim.fault();
  EXPECT_EQ(sim.step(1), Status::PhysicsError);  // stays faulted: no silent continuation
  sim.reset();
  EXPECT_TRUE(sim.fault().empty());
  EXPECT_EQ(sim.step(5), Status::Ok);
}

TEST(Simulator, PerCycleInputsRejectNonFinite) {
  Simulator sim;
  const Vector7d before = sim.joint_targets(Arm::Right);
  Vector7d q = before;
  q[3] = std::nan("");
  EXPECT_EQ(sim.set_joint_targets(Arm::Right, q), Status::InvalidInput);
  EXPECT_TRUE((sim.joint_targets(Arm::Right).array() == before.array()).all());
  EXPECT_EQ(sim.set_gripper(Arm::Left, -1.0), Status::InvalidInput);
  EXPECT_EQ(sim.set_gripper(Arm::Left, std::nan("")), Status::InvalidInput);
  EXPECT_EQ(sim.gripper_command(Arm::Left), 0.0);
}
