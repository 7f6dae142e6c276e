#include <pybind11/pybind11.h>

#include <cmath>
#include <sstream>

#include "bindings.hpp"
#include "dlomimic/control/time_warp.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_time_warp(py::module_& m) {
  py::class_<TimeWarp>(m, "TimeWarp",
                       "Error-dependent time warping of eq. (4); tau in samples of the reference.")
      .def(py::init<double, double, double>(), py::arg("delta_tau") = paper::kDeltaTau,
           py::arg("delta_tau_min") = paper::kDeltaTauMin, py::arg("p_tau") = paper::kPTau)
      .def(
          "advance",
          [](TimeWarp& self, double e_norm, double cycles) {
            if (self.advance(e_norm, cycles) != Status::Ok) {
              const bool bad_e_norm = !(e_norm >= 0.0) || !std::isfinite(e_norm);
              std::ostringstream message;
              message << "TimeWarp.advance: " << (bad_e_norm ? "e_norm" : "cycles")
                      << " must be finite and >= 0, got " << (bad_e_norm ? e_norm : cycles);
              throw InvalidSample(message.str());
            }
            return self.tau();
          },
          py::arg("e_norm"), py::arg("cycles") = 1.0,
          "One cycle of eq. (4) for the error norm e_norm [m]; returns tau [samples].")
      .def("increment", &TimeWarp::increment, py::arg("e_norm"))
      .def("reset", &TimeWarp::reset)
      .def_property_readonly("tau", &TimeWarp::tau, "current index [samples]")
      .def_property_readonly("delta_tau", &TimeWarp::delta_tau)
      .def_property_readonly("delta_tau_min", &TimeWarp::delta_tau_min)
      .def_property_readonly("p_tau", &TimeWarp::p_tau)
      .def("__repr__", [](const TimeWarp& self) {
        std::ostringstream out;
        out << "TimeWarp(delta_tau=" << self.delta_tau() << ", delta_tau_min="
            << self.delta_tau_min() << ", p_tau=" << self.p_tau() << ", tau=" << self.tau() << ")";
        return out.str();
      });
}

}  // namespace dlomimic::bindings
