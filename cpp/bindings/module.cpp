#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/version.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "dlomimic compiled core: variable admittance, time warping, segmentation, simulation.";
  m.attr("__version__") = dlomimic::kVersion;
  dlomimic::bindings::bind_error(m);
}
