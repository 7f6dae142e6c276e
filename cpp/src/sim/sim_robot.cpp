#include "dlomimic/sim/sim_robot.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "validate.hpp"

namespace dlomimic::sim {

void validate(const SimRobotParams& p) {
  validate(p.control);
  dlomimic::validate(p.limits);
  require::non_negative("SimRobotParams.testbed_noise [m]", p.testbed_noise);
}

namespace {

const SimRobotParams& checked(const Simulator& simulator, const SimRobotParams& p) {
  validate(p);
  for (Arm arm : kArms) {
    if (!simulator.has_arm(arm)) {
      throw ParameterError(std::string("SimRobot: the simulator's model has no ") + to_string(arm) +
                           " arm; a SimRobot needs both 'left' and 'right'");
    }
  }
  return p;
}

}  // namespace

SimRobot::SimRobot(Simulator& simulator, const SimRobotParams& params)
    : sim_(simulator),
      params_(checked(simulator, params)),
      controllers_{CartesianController(simulator.model(), Arm::Left, params.control, params.limits),
                   CartesianController(simulator.model(), Arm::Right, params.control, params.limits)},
      rng_(params.seed) {
  fault_.reserve(256);
  reset();
}

void SimRobot::refresh_kinematics() {
  mj_kinematics(sim_.model(), sim_.data());
  mj_comPos(sim_.model(), sim_.data());
}

void SimRobot::sample_testbed_noise() {
  // Uniform in the ball of radius testbed_noise: direction from a normal sample, radius r*u^(1/3).
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Vector3 direction(normal(rng_), normal(rng_), normal(rng_));
  const double n = direction.norm();
  direction = n > 0.0 ? Vector3(direction / n) : Vector3::UnitX();
  testbed_offset_ = params_.testbed_noise * std::cbrt(uniform(rng_)) * direction;
}

void SimRobot::reset() {
  refresh_kinematics();
  for (Arm arm : kArms) {
    controllers_[index(arm)].reset(sim_.data());
    sim_.set_joint_targets(arm, controllers_[index(arm)].joint_targets());
  }
  stopped_ = {false, false};
  force_allowance_ = {params_.limits.contact_force, params_.limits.contact_force};
  fault_.clear();
  sample_testbed_noise();
  sense();
}

Vector7 SimRobot::testbed_pose_estimate() const {
  Vector7 pose = sim_.testbed_pose();
  pose.head<3>() += testbed_offset_;
  return pose;
}

Status SimRobot::command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) {
  if (stopped_[index(arm)]) return Status::SafetyStop;
  return controllers_[index(arm)].command_pose(pose);
}

Status SimRobot::command_gripper(Arm arm, double force) { return sim_.set_gripper(arm, force); }

void SimRobot::sense() {
  for (Arm arm : kArms) {
    ArmState& s = state_[index(arm)];
    s.pose = sim_.ee_pose(arm);
    s.wrench = sim_.wrench(arm);
    s.q = sim_.joint_positions(arm);
    s.qd = sim_.joint_velocities(arm);
    s.gripper_opening = sim_.gripper_opening(arm);
    s.gripper_command = sim_.gripper_command(arm);
    s.grasp_point = sim_.grasp_point(arm);
  }
}

Status SimRobot::step() {
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  const double dt = period();
  const auto t0 = Clock::now();
  for (Arm arm : kArms) {
    if (stopped_[index(arm)]) continue;  // holds the joint targets set at the stop
    CartesianController& c = controllers_[index(arm)];
    c.update(sim_.data(), dt);
    sim_.set_joint_targets(arm, c.joint_targets());
  }
  const auto t1 = Clock::now();
  const Status physics = sim_.step(1);
  const auto t2 = Clock::now();
  profile_.cycles += 1;
  profile_.control_s += seconds(t0, t1);
  profile_.physics_s += seconds(t1, t2);
  if (physics != Status::Ok) {
    fault_ = sim_.fault();
    return Status::PhysicsError;
  }
  sense();
  for (Arm arm : kArms) {
    const int i = index(arm);
    if (stopped_[i]) continue;
    const double force = state_[i].wrench.head<3>().norm();
    if (force <= params_.limits.contact_force) force_allowance_[i] = params_.limits.contact_force;
    if (!(force <= force_allowance_[i])) {  // also stops on a non-finite force
      controllers_[i].hold(sim_.data());
      sim_.set_joint_targets(arm, controllers_[i].joint_targets());
      stopped_[i] = true;
      char buffer[256];
      format_force_fault(buffer, sizeof(buffer), to_string(arm), force, params_.limits.contact_force,
                         time());
      fault_.assign(buffer);  // capacity reserved at construction: no allocation
    }
  }
  profile_.sense_s += seconds(t2, Clock::now());
  if (stopped_[0] || stopped_[1]) return Status::SafetyStop;
  return Status::Ok;
}

Status SimRobot::run(int n) {
  for (int k = 0; k < n; ++k) {
    const Status s = step();
    if (s != Status::Ok) return s;
  }
  return Status::Ok;
}

void SimRobot::clear_safety_stop(Arm arm) {
  const int i = index(arm);
  if (!stopped_[i]) return;
  refresh_kinematics();
  controllers_[i].hold(sim_.data());
  stopped_[i] = false;
  force_allowance_[i] =
      std::max(params_.limits.contact_force, state_[i].wrench.head<3>().norm());
  if (!stopped_[0] && !stopped_[1]) fault_.clear();
}

}  // namespace dlomimic::sim
