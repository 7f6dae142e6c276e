// Cartesian control (differential IK, rate limits) and the safety layer, first as pure maths, then
// through the physics of the default scene with the joint servos (dlomimic::sim::SimRobot).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <cstdio>

#include "allocation_counter.hpp"
#include "dlomimic/math/so3.hpp"
#include "dlomimic/robot/differential_ik.hpp"
#include "dlomimic/robot/safety.hpp"
#include "dlomimic/sim/cartesian_controller.hpp"
#include "dlomimic/sim/sim_robot.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace dlomimic {
namespace {

using sim::SimRobot;
using sim::SimRobotParams;
using sim::Simulator;

Matrix67 random_jacobian(unsigned seed) {
  std::srand(seed);
  return Matrix67::Random();
}

const Vector7d kLo = Vector7d::Constant(-2.9), kHi = Vector7d::Constant(2.9);
const Vector7d kBigStep = Vector7d::Constant(1e3);

TEST(DifferentialIk, ExactAwayFromSingularities) {
  DifferentialIkParams p;
  p.posture_gain = 0.0;
  const Matrix67 J = random_jacobian(1);
  Vector6 dx;
  dx << 0.001, -0.002, 0.0005, 0.003, 0.0, -0.001;
  const auto r = differential_ik_step(p, J, dx, Vector7d::Zero(), Vector7d::Zero(), kLo, kHi,
                                      kBigStep, 0.001);
  EXPECT_GT(r.sigma_min, p.singular_threshold);
  EXPECT_EQ(r.damping, 0.0);
  EXPECT_LT((J * r.dq - dx).norm(), 1e-12);
  // Minimum norm: equals the Moore-Penrose solution.
  const Eigen::Matrix<double, 7, 6> pinv = J.completeOrthogonalDecomposition().pseudoInverse();
  EXPECT_LT((r.dq - pinv * dx).norm(), 1e-12);
}

TEST(DifferentialIk, NullSpaceTaskDoesNotMoveTheEndEffector) {
  DifferentialIkParams p;
  p.posture_gain = 5.0;
  const Matrix67 J = random_jacobian(2);
  const Vector7d q = Vector7d::Constant(0.3), q_pref = Vector7d::Constant(-0.2);
  const auto r = differential_ik_step(p, J, Vector6::Zero(), q, q_pref, kLo, kHi, kBigStep, 0.001);
  EXPECT_GT(r.dq.norm(), 1e-5);          // the posture task moves the joints ...
  EXPECT_LT((J * r.dq).norm(), 1e-12);   // ... without moving the end effector
  EXPECT_GT(r.dq.dot(q_pref - q), 0.0);  // towards the preferred posture
}

TEST(DifferentialIk, JointLimitAvoidancePushesOutOfTheMargin) {
  DifferentialIkParams p;
  p.posture_gain = 0.0;
  const Matrix67 J = random_jacobian(3);
  Vector7d q = Vector7d::Zero();
  q[2] = kHi[2] - 0.05;  // inside the 0.17 rad margin
  const auto r = differential_ik_step(p, J, Vector6::Zero(), q, q, kLo, kHi, kBigStep, 0.001);
  // Null-space projection of the push -(q - (hi - margin)) * k_limit * dt on joint 2.
  Vector7d z = Vector7d::Zero();
  z[2] = p.limit_gain * (kHi[2] - p.limit_margin - q[2]) * 0.001;
  const Eigen::Matrix<double, 7, 6> pinv = J.completeOrthogonalDecomposition().pseudoInverse();
  const Vector7d expected = (Eigen::Matrix<double, 7, 7>::Identity() - pinv * J) * z;
  EXPECT_LT((r.dq - expected).norm(), 1e-12);
  EXPECT_LT(r.dq[2], 0.0);
}

TEST(DifferentialIk, DampedAndFiniteAtASingularity) {
  DifferentialIkParams p;
  Matrix67 J = random_jacobian(4);
  J.row(5) = J.row(4);  // rank 5
  Vector6 dx = Vector6::Zero();
  dx[5] = 0.01;  // partly along the lost direction
  const auto r = differential_ik_step(p, J, dx, Vector7d::Zero(), Vector7d::Zero(), kLo, kHi,
                                      kBigStep, 0.001);
  EXPECT_TRUE(r.dq.allFinite());
  EXPECT_NEAR(r.sigma_min, 0.0, 1e-7);
  EXPECT_NEAR(r.damping, p.damping_max, 1e-9);
  // DLS solution J^T (J J^T + l^2 I)^-1 dx computed independently.
  const Eigen::Matrix<double, 6, 6> A =
      J * J.transpose() + p.damping_max * p.damping_max * Eigen::Matrix<double, 6, 6>::Identity();
  EXPECT_LT((r.dq - J.transpose() * A.ldlt().solve(dx)).norm(), 1e-10);
}

TEST(DifferentialIk, JointStepLimitKeepsTheDirection) {
  DifferentialIkParams p;
  p.posture_gain = 0.0;
  const Matrix67 J = random_jacobian(5);
  Vector6 dx = Vector6::Constant(0.05);
  const Vector7d max_step = Vector7d::Constant(0.001);
  const auto free = differential_ik_step(p, J, dx, Vector7d::Zero(), Vector7d::Zero(), kLo, kHi,
                                         kBigStep, 0.001);
  const auto r = differential_ik_step(p, J, dx, Vector7d::Zero(), Vector7d::Zero(), kLo, kHi,
                                      max_step, 0.001);
  EXPECT_LT(r.step_scale, 1.0);
  EXPECT_NEAR(r.dq.cwiseAbs().maxCoeff(), 0.001, 1e-15);
  EXPECT_LT((r.dq - r.step_scale * free.dq).norm(), 1e-15);
}

TEST(Safety, MotionLimiterRespectsSpeedAndAccelerationAndArrives) {
  LimitedMotion motion;
  Pose target;
  target.position = Vector3(0.3, 0.4, 0.0);  // 0.5 m away
  target.orientation = exp_so3(Vector3(0.0, 0.0, 1.0));
  SafetyLimits limits;
  limits.linear_speed = 0.25;
  limits.linear_acceleration = 0.8;
  limits.angular_speed = 0.5;
  limits.angular_acceleration = 5.0;
  const double dt = 0.001;
  int steps = 0, linear_arrival = -1, angular_arrival = -1;
  Vector3 v_before = Vector3::Zero(), w_before = Vector3::Zero();
  while (steps < 10000 && (linear_arrival < 0 || angular_arrival < 0)) {
    const Vector6 d = limit_motion(motion, target, limits, dt);
    const Vector3 v = d.head<3>() / dt, w = d.tail<3>() / dt;
    EXPECT_LE(v.norm(), limits.linear_speed * (1 + 1e-12));
    EXPECT_LE(w.norm(), limits.angular_speed * (1 + 1e-12));
    // Acceleration bounded; the final snap onto the target may take up to twice the bound.
    EXPECT_LE((v - v_before).norm(), 2.0 * limits.linear_acceleration * dt * (1 + 1e-9));
    EXPECT_LE((w - w_before).norm(), 2.0 * limits.angular_acceleration * dt * (1 + 1e-9));
    v_before = v;
    w_before = w;
    ++steps;
    if (linear_arrival < 0 && (motion.pose.position - target.position).norm() == 0.0) {
      linear_arrival = steps;
    }
    if (angular_arrival < 0 &&
        orientation_error(motion.pose.orientation, target.orientation).norm() < 1e-12) {
      angular_arrival = steps;
    }
  }
  // Trapezoidal profiles: distance / v_max + v_max / a_max.
  EXPECT_NEAR(linear_arrival * dt, 0.5 / 0.25 + 0.25 / 0.8, 0.003);
  EXPECT_NEAR(angular_arrival * dt, 1.0 / 0.5 + 0.5 / 5.0, 0.003);
  EXPECT_EQ(motion.linear_velocity, Vector3::Zero());
}

TEST(Safety, FaultMessageAndValidation) {
  char buffer[256];
  format_force_fault(buffer, sizeof(buffer), "left", 123.456, 80.0, 1.2345);
  EXPECT_STREQ(buffer,
               "safety stop: left arm contact force 123.5 N exceeds the limit 80.0 N at t = 1.234 s");
  SafetyLimits limits;
  limits.joint_velocity[3] = -1.0;
  try {
    validate(limits);
    FAIL() << "expected ParameterError";
  } catch (const ParameterError& e) {
    EXPECT_STREQ(e.what(), "SafetyLimits.joint_velocity[3] [rad/s] must be finite and > 0, got -1");
  }
}

// ---- through the physics ------------------------------------------------------------------------

Vector7 pose_vector(const Vector3& p, const Quaternion& q) {
  Vector7 v;
  v << p, q.w(), q.x(), q.y(), q.z();
  return v;
}

double position_error(const ArmState& s, const Vector7& target) {
  return (s.pose.head<3>() - target.head<3>()).norm();
}

double orientation_error_of(const ArmState& s, const Vector7& target) {
  return orientation_error(Pose::from_vector(s.pose).orientation,
                           Pose::from_vector(target).orientation)
      .norm();
}

bool within_limits(const sim::CartesianController& c, const Vector7d& q) {
  return (q.array() >= c.lower_limits().array()).all() && (q.array() <= c.upper_limits().array()).all();
}

TEST(CartesianController, JacobianMatchesFiniteDifferences) {
  Simulator simulator;
  const mjModel* m = simulator.model();
  mjData* d = simulator.data();
  sim::CartesianController c(m, Arm::Left, sim::CartesianControllerParams(), SafetyLimits());
  mj_kinematics(m, d);
  mj_comPos(m, d);
  c.reset(d);
  ASSERT_EQ(c.update(d, 0.001), Status::Ok);
  const Matrix67 J = c.jacobian();
  const Pose p0 = sim::site_pose_in_body(m, d, c.site_id(), c.base_body_id());
  const double h = 1e-7;
  Matrix67 fd;
  for (int i = 0; i < 7; ++i) {
    d->qpos[c.qpos_addresses()[i]] += h;
    mj_kinematics(m, d);
    const Pose p = sim::site_pose_in_body(m, d, c.site_id(), c.base_body_id());
    d->qpos[c.qpos_addresses()[i]] -= h;
    fd.block<3, 1>(0, i) = (p.position - p0.position) / h;
    fd.block<3, 1>(3, i) = orientation_error(p.orientation, p0.orientation) / h;
  }
  EXPECT_LT((J - fd).cwiseAbs().maxCoeff(), 1e-5) << "J\n" << J << "\nfd\n" << fd;
}

TEST(CartesianController, ChainKinematicsEqualMujocosOnRandomPostures) {
  // The controller's own forward kinematics and Jacobian (the arm's chain only) against
  // mj_kinematics + mj_comPos + mj_jacSite on the whole model, at random joint angles.
  Simulator simulator;
  const mjModel* m = simulator.model();
  mjData* d = simulator.data();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<mjtNum> jacp(3 * static_cast<std::size_t>(m->nv)), jacr(jacp.size());
  for (Arm arm : kArms) {
    sim::CartesianController c(m, arm, sim::CartesianControllerParams(), SafetyLimits());
    for (int trial = 0; trial < 20; ++trial) {
      for (int i = 0; i < 7; ++i) d->qpos[c.qpos_addresses()[i]] = 0.9 * c.upper_limits()[i] * unit(rng);
      mj_kinematics(m, d);
      mj_comPos(m, d);
      c.reset(d);
      ASSERT_EQ(c.update(d, 0.001), Status::Ok);  // FK and Jacobian at the joints just set
      const Pose expected = sim::site_pose_in_body(m, d, c.site_id(), c.base_body_id());
      EXPECT_LT((c.kinematic_pose().position - expected.position).norm(), 1e-12);
      EXPECT_LT(orientation_error(c.kinematic_pose().orientation, expected.orientation).norm(), 1e-12);
      mj_jacSite(m, d, jacp.data(), jacr.data(), c.site_id());
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * c.base_body_id());
      for (int i = 0; i < 7; ++i) {
        const int k = c.dof_addresses()[i];
        const Vector3 lin(jacp[k], jacp[m->nv + k], jacp[2 * m->nv + k]);
        const Vector3 ang(jacr[k], jacr[m->nv + k], jacr[2 * m->nv + k]);
        EXPECT_LT((c.jacobian().block<3, 1>(0, i) - R.transpose() * lin).norm(), 1e-12) << "column " << i;
        EXPECT_LT((c.jacobian().block<3, 1>(3, i) - R.transpose() * ang).norm(), 1e-12) << "column " << i;
      }
    }
  }
}

TEST(CartesianController, ReachesAReachablePoseThroughTheServos) {
  Simulator simulator;
  SimRobot robot(simulator);
  const Vector7 start = robot.state(Arm::Left).pose;
  const Quaternion q_target =
      exp_so3(Vector3(0.2, -0.15, 0.25)) * Pose::from_vector(start).orientation;
  const Vector7 target =
      pose_vector(start.head<3>() + Vector3(0.08, 0.06, 0.10), q_target.normalized());
  ASSERT_EQ(robot.command_pose(Arm::Left, target), Status::Ok);
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(robot.step(), Status::Ok) << robot.fault();
    ASSERT_TRUE(within_limits(robot.controller(Arm::Left), robot.state(Arm::Left).q));
  }
  EXPECT_LT(position_error(robot.state(Arm::Left), target), 1e-3);
  EXPECT_LT(orientation_error_of(robot.state(Arm::Left), target), 1e-3);
  // The other arm held its pose meanwhile.
  EXPECT_LT((robot.state(Arm::Right).pose - robot.controller(Arm::Right).commanded_pose().to_vector())
                .head<3>()
                .norm(),
            1e-3);
}

TEST(CartesianController, SpeedLimitsHoldOnTheMeasuredMotion) {
  Simulator simulator;
  SimRobotParams params;
  params.limits.linear_speed = 0.2;
  params.limits.angular_speed = 0.5;
  SimRobot robot(simulator, params);
  const Vector7 start = robot.state(Arm::Left).pose;
  const Quaternion q_target = exp_so3(Vector3(0.0, 0.0, 0.4)) * Pose::from_vector(start).orientation;
  const Vector7 target = pose_vector(start.head<3>() + Vector3(0.0, 0.0, 0.15), q_target);
  ASSERT_EQ(robot.command_pose(Arm::Left, target), Status::Ok);
  double v_max = 0.0, w_max = 0.0;
  Vector7 previous = start;
  // Finite differences over 10 ms windows (the servo transients average out).
  for (int k = 0; k < 1200; ++k) {
    ASSERT_EQ(robot.step(), Status::Ok) << robot.fault();
    if ((k + 1) % 10 == 0) {
      const Vector7 now = robot.state(Arm::Left).pose;
      v_max = std::max(v_max, (now.head<3>() - previous.head<3>()).norm() / 0.01);
      w_max = std::max(w_max, orientation_error(Pose::from_vector(now).orientation,
                                                Pose::from_vector(previous).orientation)
                                      .norm() /
                                  0.01);
      previous = now;
    }
  }
  EXPECT_LE(v_max, 1.05 * params.limits.linear_speed);
  EXPECT_LE(w_max, 1.05 * params.limits.angular_speed);
  EXPECT_GT(v_max, 0.8 * params.limits.linear_speed);  // the limit, not the IK, set the pace
  EXPECT_LT(position_error(robot.state(Arm::Left), target), 1e-3);
}

TEST(CartesianController, JointVelocityLimitHolds) {
  Simulator simulator;
  SimRobotParams params;
  params.limits.joint_velocity = Vector7d::Constant(0.15);
  SimRobot robot(simulator, params);
  const Vector7 start = robot.state(Arm::Left).pose;
  const Quaternion q_target = exp_so3(Vector3(0.0, 0.0, 0.6)) * Pose::from_vector(start).orientation;
  const Vector7 target = pose_vector(start.head<3>() + Vector3(0.1, 0.0, 0.1), q_target);
  ASSERT_EQ(robot.command_pose(Arm::Left, target), Status::Ok);
  Vector7d target_before = robot.controller(Arm::Left).joint_targets();
  double qd_cmd = 0.0, qd_measured = 0.0;
  for (int k = 0; k < 1000; ++k) {
    ASSERT_EQ(robot.step(), Status::Ok) << robot.fault();
    const Vector7d t = robot.controller(Arm::Left).joint_targets();
    qd_cmd = std::max(qd_cmd, (t - target_before).cwiseAbs().maxCoeff() / 0.001);
    qd_measured = std::max(qd_measured, robot.state(Arm::Left).qd.cwiseAbs().maxCoeff());
    target_before = t;
  }
  EXPECT_LE(qd_cmd, 0.15 + 1e-9);
  EXPECT_GT(qd_cmd, 0.14);  // binding
  EXPECT_LE(qd_measured, 1.1 * 0.15);
}

TEST(CartesianController, UnreachablePoseDegradesGracefully) {
  Simulator simulator;
  SimRobotParams params;
  params.limits.linear_speed = 1.0;
  SimRobot robot(simulator, params);
  const Vector7 start = robot.state(Arm::Left).pose;
  const Vector7 target = pose_vector(start.head<3>() + Vector3(1.5, 0.8, 0.3),
                                     Pose::from_vector(start).orientation);
  ASSERT_EQ(robot.command_pose(Arm::Left, target), Status::Ok);
  double previous = position_error(robot.state(Arm::Left), target);
  const double initial = previous;
  for (int k = 0; k < 2500; ++k) {
    ASSERT_EQ(robot.step(), Status::Ok) << robot.fault();
    const ArmState& s = robot.state(Arm::Left);
    ASSERT_TRUE(s.pose.allFinite() && s.q.allFinite() &&
                robot.controller(Arm::Left).joint_targets().allFinite());
    ASSERT_TRUE(within_limits(robot.controller(Arm::Left), s.q));
    if ((k + 1) % 100 == 0) {
      const double e = position_error(s, target);
      EXPECT_LE(e, previous + 2e-3) << "at step " << k;  // monotonic up to servo ringing
      previous = e;
    }
  }
  EXPECT_LT(previous, initial - 0.3);  // it got much closer ...
  EXPECT_GT(robot.controller(Arm::Left).last_ik().damping, 0.0);  // ... into the damped region
}

// Table top in the base frame, and a free spot on it for the left arm: beside the tube (x = 0.5)
// and beyond the walls of constraint 2 (default offset layout: x = 0.6 +- 0.045, y = 0.25 +- 0.06).
struct TableSpot {
  double z_top;
  Vector3 above;
};

TableSpot table_spot(const Simulator& simulator) {
  const Vector7 testbed = simulator.testbed_pose();
  return {testbed[2], Vector3(testbed[0] - 0.08, 0.45, testbed[2] + 0.12)};
}

TEST(Safety, ContactForceStopsTheArmWithTheExactMessage) {
  Simulator simulator;
  SimRobot robot(simulator);
  const TableSpot spot = table_spot(simulator);
  const Quaternion down = Pose::from_vector(robot.state(Arm::Left).pose).orientation;
  ASSERT_EQ(robot.command_pose(Arm::Left, pose_vector(spot.above, down)), Status::Ok);
  ASSERT_EQ(robot.run(1000), Status::Ok) << robot.fault();
  // Push 10 cm into the table.
  ASSERT_EQ(robot.command_pose(Arm::Left, pose_vector(Vector3(spot.above.x(), spot.above.y(),
                                                              spot.z_top - 0.10),
                                                      down)),
            Status::Ok);
  Status status = Status::Ok;
  int k = 0;
  long allocations = 0;
  double force = 0.0, force_z = 0.0, t_stop = 0.0;  // sensed at the cycle that stopped the arm
  {
    // The 1 kHz path (IK, Simulator::step, sensing, the stop and its message, stopped steps)
    // never allocates.
    dlomimic::testing::CountAllocations counter;
    for (; k < 3000 && status == Status::Ok; ++k) status = robot.step();
    force = robot.state(Arm::Left).wrench.head<3>().norm();
    force_z = robot.state(Arm::Left).wrench[2];
    t_stop = robot.time();
    for (int j = 0; j < 20; ++j) robot.step();
    allocations = counter.count();
  }
  ASSERT_EQ(status, Status::SafetyStop) << "no stop after " << k << " steps";
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(force, robot.params().limits.contact_force);
  EXPECT_GT(force_z, 0.0);  // pushing down: +z on the end effector
  // The message is latched at the stop: the force and time of that cycle, not of later ones.
  char expected[256];
  std::snprintf(expected, sizeof(expected),
                "safety stop: left arm contact force %.1f N exceeds the limit 80.0 N at t = %.3f s",
                force, t_stop);
  EXPECT_EQ(robot.fault(), expected);
  EXPECT_TRUE(robot.stopped(Arm::Left));
  EXPECT_FALSE(robot.stopped(Arm::Right));
  // Held: pose commands are refused, the joints stay where they stopped.
  const Vector7d q_stop = robot.state(Arm::Left).q;
  EXPECT_EQ(robot.command_pose(Arm::Left, robot.state(Arm::Left).pose), Status::SafetyStop);
  EXPECT_EQ(robot.run(200), Status::SafetyStop);
  EXPECT_EQ(robot.step(), Status::SafetyStop);
  EXPECT_LT((robot.state(Arm::Left).q - q_stop).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_EQ(robot.fault(), expected);
  robot.clear_safety_stop(Arm::Left);
  EXPECT_EQ(robot.fault(), "");
  EXPECT_EQ(robot.command_pose(Arm::Left, pose_vector(spot.above, down)), Status::Ok);
}

TEST(SimRobot, PressingOnTheTableReadsTheCommandedStiffness) {
  // The paper's Cartesian admittance in z (Sec. IV-B: m = 8 kg, d = 600 Ns/m, k = 400 N/m):
  // m a + d v + k (z - z0) = f_z with z0 = 3 cm below the surface. At rest on the table the sensed
  // force must be k (z - z0) with z the MEASURED height: pushing down reads +z on the end effector.
  Simulator simulator;
  SimRobot robot(simulator);
  const TableSpot spot = table_spot(simulator);
  const Quaternion down = Pose::from_vector(robot.state(Arm::Left).pose).orientation;
  const double z_surface_tcp = spot.z_top + 0.03;  // fingertips are 30 mm below the TCP
  // Over the spot first: the straight line down from the home pose would cross constraint 2's
  // walls (offset layout).
  ASSERT_EQ(robot.command_pose(Arm::Left, pose_vector(spot.above, down)), Status::Ok);
  ASSERT_EQ(robot.run(1000), Status::Ok) << robot.fault();
  ASSERT_EQ(robot.command_pose(Arm::Left, pose_vector(Vector3(spot.above.x(), spot.above.y(),
                                                              z_surface_tcp + 0.005),
                                                      down)),
            Status::Ok);
  ASSERT_EQ(robot.run(1200), Status::Ok) << robot.fault();
  EXPECT_GT(robot.state(Arm::Left).pose[2], z_surface_tcp + 0.003);  // not touching yet
  const double k = 400.0, d = 600.0, m = 8.0;
  const double z0 = z_surface_tcp - 0.03;
  double z = robot.state(Arm::Left).pose[2], v = 0.0, f_max = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const double f = robot.state(Arm::Left).wrench[2];
    const double a = (f - d * v - k * (z - z0)) / m;
    v += a * 0.001;
    z += v * 0.001;
    ASSERT_EQ(robot.command_pose(Arm::Left, pose_vector(Vector3(spot.above.x(), spot.above.y(), z), down)),
              Status::Ok);
    ASSERT_EQ(robot.step(), Status::Ok) << robot.fault();
    f_max = std::max(f_max, robot.state(Arm::Left).wrench.head<3>().norm());
  }
  const ArmState& s = robot.state(Arm::Left);
  const double expected = k * (s.pose[2] - z0);
  EXPECT_NEAR(s.pose[2], z_surface_tcp, 1e-3);  // resting on the table
  EXPECT_GT(s.wrench[2], 0.0);
  EXPECT_NEAR(s.wrench[2], expected, 0.05 * expected) << "z " << s.pose[2] << " z0 " << z0;
  EXPECT_LT(f_max, 2.0 * expected);  // no impact spike
}


TEST(SimRobot, TestbedEstimateIsTheTruthPlusBoundedSeededNoise) {
  Simulator simulator;
  SimRobotParams params;
  params.seed = 7;
  SimRobot a(simulator, params), b(simulator, params);
  const Vector7 truth = simulator.testbed_pose();
  const Vector7 ea = a.testbed_pose_estimate();
  EXPECT_EQ(ea, b.testbed_pose_estimate());  // same seed, same sample
  const double offset = (ea.head<3>() - truth.head<3>()).norm();
  EXPECT_GT(offset, 0.0);
  EXPECT_LE(offset, 0.005);
  EXPECT_EQ(ea.tail<4>(), truth.tail<4>());
  a.reset();
  EXPECT_NE(a.testbed_pose_estimate(), ea);  // a new session draws a new sample
}

TEST(SimRobot, RejectsBadInputWithoutChangingTheCommand) {
  Simulator simulator;
  SimRobot robot(simulator);
  const Vector7 before = robot.controller(Arm::Left).commanded_pose().to_vector();
  Vector7 bad = before;
  bad[1] = std::nan("");
  EXPECT_EQ(robot.command_pose(Arm::Left, bad), Status::InvalidInput);
  bad = before;
  bad.tail<4>() *= 2.0;  // not a unit quaternion
  EXPECT_EQ(robot.command_pose(Arm::Left, bad), Status::InvalidInput);
  EXPECT_EQ(robot.controller(Arm::Left).commanded_pose().to_vector(), before);
  EXPECT_EQ(robot.command_gripper(Arm::Left, -1.0), Status::InvalidInput);
  SimRobotParams params;
  params.testbed_noise = -0.1;
  EXPECT_THROW(SimRobot(simulator, params), ParameterError);
}

}  // namespace
}  // namespace dlomimic
