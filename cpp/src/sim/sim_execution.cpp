#include "dlomimic/sim/sim_execution.hpp"

namespace dlomimic::sim {

TaskRunnerParams SimExecution::with_base(TaskRunnerParams params, const Simulator& simulator) {
  params.base_pose = simulator.base_pose();
  return params;
}

SimExecution::SimExecution(Simulator& simulator, TaskPlan plan, TaskRunnerParams params,
                           const SimRobotParams& robot_params)
    : simulator_(simulator),
      robot_(simulator, robot_params),
      runner_(robot_, std::move(plan), with_base(std::move(params), simulator)) {}

}  // namespace dlomimic::sim
