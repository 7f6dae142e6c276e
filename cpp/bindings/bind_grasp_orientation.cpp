#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/perception/grasp_orientation.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_grasp_orientation(py::module_& m) {
  m.def(
      "grasp_orientation",
      [](const Array& R_ref, const Array& n) {
        return grasp_orientation(matrix3_arg(R_ref, "grasp_orientation", "R_ref"),
                                 vector_arg<3>(n, "grasp_orientation", "n"));
      },
      py::arg("R_ref"), py::arg("n"),
      "Sec. IV-A-5: grasp rotation (3, 3) with columns (n s a) closest to the reference grasp "
      "R_ref (3, 3) for the tube axis n (3,); n is flipped to agree with R_ref's first column.");
}

}  // namespace dlomimic::bindings
