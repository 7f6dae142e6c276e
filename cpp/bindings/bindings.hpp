#pragma once
// One bind_<concept>() per binding file; module.cpp calls them in dependency order.
#include <pybind11/pybind11.h>

namespace dlomimic::bindings {

void bind_error(pybind11::module_& m);

}  // namespace dlomimic::bindings
