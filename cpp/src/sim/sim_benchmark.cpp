#include "dlomimic/sim/sim_benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <vector>

#include "dlomimic/sim/sim_robot.hpp"

namespace dlomimic::sim {

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

double us_since(Clock::time_point t0, int n) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / n;
}

}  // namespace

SimTiming time_sim_robot(Simulator& simulator, int steps) {
  if (steps < 100) {
    throw ParameterError("time_sim_robot: steps must be >= 100, got " + std::to_string(steps));
  }
  const SimState saved = simulator.save();
  const mjModel* m = simulator.model();
  mjData* bare = mj_copyData(nullptr, m, simulator.data());
  SimTiming timing;
  timing.steps = steps;
  {
    SimRobot robot(simulator);
    for (Arm arm : kArms) {
      Vector7 target = robot.state(arm).pose;
      target[0] += 0.05;
      target[2] += 0.05;
      robot.command_pose(arm, target);
    }
    constexpr int kBlock = 100;
    std::vector<double> bare_us, cycle_us, ik_us, refresh_us;
    for (int done = 0; done < steps; done += kBlock) {
      auto t0 = Clock::now();
      for (int i = 0; i < kBlock; ++i) mj_step(m, bare);
      bare_us.push_back(us_since(t0, kBlock));
      t0 = Clock::now();
      for (int i = 0; i < kBlock; ++i) robot.step();
      cycle_us.push_back(us_since(t0, kBlock));
    }
    // Components, on the live data at the final state (no physics between the calls).
    sim::CartesianController ik(m, Arm::Left, robot.params().control, robot.params().limits);
    ik.reset(simulator.data());
    Vector7 target = robot.state(Arm::Left).pose;
    target[2] += 0.1;
    ik.command_pose(target);
    for (int b = 0; b < 10; ++b) {
      auto t0 = Clock::now();
      for (int i = 0; i < kBlock; ++i) ik.update(simulator.data(), 0.001);
      ik_us.push_back(us_since(t0, kBlock));
      t0 = Clock::now();
      for (int i = 0; i < kBlock; ++i) {
        mj_kinematics(m, simulator.data());
        mj_comPos(m, simulator.data());
        for (Arm arm : kArms) {
          volatile double sink = simulator.ee_pose(arm)[0] + simulator.wrench(arm)[0] +
                                 simulator.grasp_point(arm) + simulator.gripper_opening(arm) +
                                 simulator.joint_positions(arm)[0];
          (void)sink;
        }
      }
      refresh_us.push_back(us_since(t0, kBlock));
    }
    timing.bare_step_us = median(bare_us);
    timing.control_cycle_us = median(cycle_us);
    timing.ik_us = median(ik_us);
    timing.refresh_sense_us = median(refresh_us);
    timing.contacts = simulator.data()->ncon;
  }
  mj_deleteData(bare);
  simulator.restore(saved);
  return timing;
}

}  // namespace dlomimic::sim
