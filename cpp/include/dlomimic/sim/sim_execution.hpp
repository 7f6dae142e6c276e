#pragma once
// An autonomous execution in the simulator: owns the SimRobot (Cartesian control, safety, testbed
// estimate noise) driving a Simulator and the TaskRunner walking a TaskPlan on it. This is the
// object Python holds (dlomimic._core.sim.SimExecution): run() releases the GIL and loops at 1 kHz
// in C++; the recorded base pose is the simulator's true base pose in the world.
#include "dlomimic/execution/task_runner.hpp"
#include "dlomimic/sim/sim_robot.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace dlomimic::sim {

class SimExecution {
 public:
  //! The simulator must outlive this object; SimRobot::reset() is called (commands = current
  //! poses). ParameterError for a bad plan or parameters.
  SimExecution(Simulator& simulator, TaskPlan plan, TaskRunnerParams params,
               const SimRobotParams& robot_params = SimRobotParams());

  SimRobot& robot() { return robot_; }
  TaskRunner& runner() { return runner_; }
  Simulator& simulator() { return simulator_; }

 private:
  static TaskRunnerParams with_base(TaskRunnerParams params, const Simulator& simulator);
  Simulator& simulator_;
  SimRobot robot_;
  TaskRunner runner_;
};

}  // namespace dlomimic::sim
