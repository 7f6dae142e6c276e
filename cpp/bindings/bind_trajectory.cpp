#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/control/trajectory.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

Eigen::MatrixXd matrix_arg(const Array& a, const char* name, const char* columns) {
  if (a.ndim() != 2) {
    throw ParameterError(std::string("Trajectory.") + name + " must have shape (T, " + columns +
                         "), got " + shape_of(a));
  }
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.data(), a.shape(0), a.shape(1));
}

// A read-only numpy view of the trajectory's storage, kept alive by the trajectory object.
template <typename Matrix>
py::array read_only_view(const Matrix& matrix, py::handle owner) {
  py::array view(py::dtype::of<double>(), {matrix.rows(), matrix.cols()},
                 {static_cast<py::ssize_t>(sizeof(double) * matrix.cols()),
                  static_cast<py::ssize_t>(sizeof(double))},
                 matrix.data(), owner);
  view.attr("setflags")(py::arg("write") = false);
  return view;
}

}  // namespace

void bind_trajectory(py::module_& m) {
  py::class_<Trajectory>(m, "Trajectory",
                         "A demonstrated reference: poses (T, 7) and wrenches (T, 6) every dt [s].")
      .def(py::init([](const Array& poses, const Array& wrenches, double dt) {
             return Trajectory(matrix_arg(poses, "poses", "7"),
                               matrix_arg(wrenches, "wrenches", "6"), dt);
           }),
           py::arg("poses"), py::arg("wrenches"), py::arg("dt"))
      .def(
          "sample",
          [](const Trajectory& self, double tau) {
            Vector7 pose;
            Vector6 wrench;
            if (self.sample(tau, pose, wrench) != Status::Ok) {
              std::ostringstream message;
              message << "Trajectory.sample: tau must be finite, got " << tau;
              throw InvalidSample(message.str());
            }
            return py::make_tuple(pose, wrench);
          },
          py::arg("tau"),
          "(pose (7,), wrench (6,)) at fractional index tau [samples], clamped to [0, T-1].")
      .def("slice", &Trajectory::slice, py::arg("start"), py::arg("stop"),
           "Rows [start, stop) as a new Trajectory.")
      .def("__len__", &Trajectory::size)
      .def_property_readonly("duration", &Trajectory::duration, "(T - 1) dt [s]")
      .def_property_readonly("dt", &Trajectory::dt, "sample period [s]")
      .def_property_readonly(
          "poses", [](py::object self) {
            return read_only_view(self.cast<const Trajectory&>().poses(), self);
          }, "(T, 7) read-only view, quaternions normalised")
      .def_property_readonly(
          "wrenches", [](py::object self) {
            return read_only_view(self.cast<const Trajectory&>().wrenches(), self);
          }, "(T, 6) read-only view")
      .def("__repr__", [](const Trajectory& self) {
        std::ostringstream out;
        out << "Trajectory(T=" << self.size() << ", dt=" << self.dt() << ")";
        return out.str();
      });
}

}  // namespace dlomimic::bindings
