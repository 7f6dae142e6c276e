#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/control/passivity.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_passivity(py::module_& m) {
  m.def("stiffness_potential", &stiffness_potential, py::arg("params"), py::arg("s"),
        "V(s) = integral_0^s max(k_min, k - p_k t) t dt [J] for |e| = s [m] (closed form).");
  m.def("passivity_bound", &passivity_bound, py::arg("params"),
        "Speed [m/s] of the end-effector relative to its reference below which eqs. (1)-(3) with "
        "these gains are passive for every error (docs/control.md); inf when p_m = 0.");
}

}  // namespace dlomimic::bindings
