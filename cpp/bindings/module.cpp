#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/version.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "dlomimic compiled core: variable admittance, time warping, segmentation, simulation.";
  m.attr("__version__") = dlomimic::kVersion;
  dlomimic::bindings::bind_error(m);
  dlomimic::bindings::bind_so3(m);
  dlomimic::bindings::bind_segmentation(m);
  dlomimic::bindings::bind_admittance_params(m);
  dlomimic::bindings::bind_adapted_gains(m);
  dlomimic::bindings::bind_variable_admittance(m);
  dlomimic::bindings::bind_passivity(m);
  dlomimic::bindings::bind_time_warp(m);
  dlomimic::bindings::bind_trajectory(m);
  dlomimic::bindings::bind_haptic_primitive(m);
  dlomimic::bindings::bind_grasp_orientation(m);
  dlomimic::bindings::bind_bilateral_coupling(m);
  dlomimic::bindings::bind_safety(m);
  dlomimic::bindings::bind_robot_interface(m);
  dlomimic::bindings::bind_recording_block(m);
  dlomimic::bindings::bind_task_runner(m);
#ifdef DLOMIMIC_WITH_SIM
  auto sim = m.def_submodule("sim", "The MuJoCo simulation: scene, simulator, rendering.");
  dlomimic::bindings::bind_scene(sim);
  dlomimic::bindings::bind_simulator(sim);
  dlomimic::bindings::bind_sim_robot(sim);
  dlomimic::bindings::bind_sim_benchmark(sim);
  dlomimic::bindings::bind_renderer(sim);
  dlomimic::bindings::bind_viewer(sim);
  dlomimic::bindings::bind_teleop_session(sim);
#endif
#ifdef DLOMIMIC_WITH_REMOTE
  auto remote = m.def_submodule("remote", "The robot protocol over ZeroMQ: the C++ client, the server's step.");
  dlomimic::bindings::bind_remote(remote);
#endif
}
