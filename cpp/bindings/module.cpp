#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/version.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "dlomimic compiled core: variable admittance, time warping, segmentation, simulation.";
  m.attr("__version__") = dlomimic::kVersion;
  dlomimic::bindings::bind_error(m);
  dlomimic::bindings::bind_admittance_params(m);
  dlomimic::bindings::bind_adapted_gains(m);
  dlomimic::bindings::bind_variable_admittance(m);
  dlomimic::bindings::bind_time_warp(m);
  dlomimic::bindings::bind_trajectory(m);
  dlomimic::bindings::bind_haptic_primitive(m);
  dlomimic::bindings::bind_grasp_orientation(m);
}
