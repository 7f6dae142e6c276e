#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/control/adapted_gains.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_adapted_gains(py::module_& m) {
  m.def(
      "adapted_gains",
      [](const AdmittanceParams& params, const Array& e) {
        const Vector3 error = vector_arg<3>(e, "adapted_gains", "e");
        if (!error.allFinite()) throw_invalid_sample("adapted_gains", "e", e);
        const AdaptedGains gains = adapted_gains(params, error);
        return py::make_tuple(gains.M(), gains.D(), gains.K());
      },
      py::arg("params"), py::arg("e"),
      "Eqs. (2)-(3): (M, D, K), each (3, 3), for the translational error e (3,) [m].");
}

}  // namespace dlomimic::bindings
