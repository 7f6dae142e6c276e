#pragma once
// One bind_<concept>() per binding file; module.cpp calls them in dependency order.
#include <pybind11/pybind11.h>

namespace dlomimic::bindings {

void bind_error(pybind11::module_& m);
void bind_admittance_params(pybind11::module_& m);
void bind_adapted_gains(pybind11::module_& m);
void bind_variable_admittance(pybind11::module_& m);
void bind_time_warp(pybind11::module_& m);
void bind_trajectory(pybind11::module_& m);
void bind_haptic_primitive(pybind11::module_& m);
void bind_grasp_orientation(pybind11::module_& m);

}  // namespace dlomimic::bindings
