#pragma once
// One bind_<concept>() per binding file; module.cpp calls them in dependency order.
#include <pybind11/pybind11.h>

namespace dlomimic {
class HapticPrimitive;
class RecordingBlock;
}  // namespace dlomimic

namespace dlomimic::bindings {

//! The log of a haptic primitive as a dict of arrays (time, tau, e, e_norm, m, d, k and the energy
//! account: storage, power_*, tank); shared by HapticPrimitive.log and TaskRunner.haptic_log
//! (defined in bind_haptic_primitive.cpp).
pybind11::dict haptic_log_dict(const HapticPrimitive& primitive);

//! The valid rows of a recording block as a dict stream name -> (n, k) / (n,) array (copies);
//! shared by TeleopSession.run/replay and TaskRunner.block (defined in bind_recording_block.cpp).
pybind11::dict block_dict(const RecordingBlock& block);

//! dlomimic.core.PassivityWarning (a UserWarning; created once, bound by bind_error).
pybind11::handle passivity_warning_type();

void bind_error(pybind11::module_& m);
void bind_so3(pybind11::module_& m);  // the submodule dlomimic._core.so3
void bind_segmentation(pybind11::module_& m);
void bind_admittance_params(pybind11::module_& m);
void bind_adapted_gains(pybind11::module_& m);
void bind_variable_admittance(pybind11::module_& m);
void bind_passivity(pybind11::module_& m);
void bind_time_warp(pybind11::module_& m);
void bind_trajectory(pybind11::module_& m);
void bind_haptic_primitive(pybind11::module_& m);
void bind_grasp_orientation(pybind11::module_& m);
void bind_bilateral_coupling(pybind11::module_& m);
void bind_safety(pybind11::module_& m);
void bind_robot_interface(pybind11::module_& m);
void bind_recording_block(pybind11::module_& m);  // recording_streams()
void bind_task_runner(pybind11::module_& m);  // TaskPlan, TaskRunnerParams, CyclePacer, TaskRunner
// The simulation (only built with DLOMIMIC_WITH_SIM); they bind into the submodule dlomimic._core.sim.
void bind_scene(pybind11::module_& sim);
void bind_simulator(pybind11::module_& sim);
void bind_sim_robot(pybind11::module_& sim);
void bind_sim_benchmark(pybind11::module_& sim);
void bind_renderer(pybind11::module_& sim);
void bind_viewer(pybind11::module_& sim);
void bind_teleop_session(pybind11::module_& sim);
// The remote robot (only built with DLOMIMIC_WITH_REMOTE); binds into dlomimic._core.remote.
void bind_remote(pybind11::module_& remote);

}  // namespace dlomimic::bindings
