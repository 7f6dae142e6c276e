#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/control/haptic_primitive.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

py::dict haptic_log_dict(const HapticPrimitive& primitive) {
  const auto n = static_cast<Eigen::Index>(primitive.log_size());
  const auto& log = primitive.log();
  py::dict out;
  const auto column = [&](int c) { return Eigen::VectorXd(log.col(c).head(n)); };
  out["time"] = column(HapticPrimitive::kTime);
  out["tau"] = column(HapticPrimitive::kTau);
  out["e"] = Eigen::MatrixXd(log.block(0, HapticPrimitive::kEx, n, 3));
  out["e_norm"] = column(HapticPrimitive::kENorm);
  out["m"] = column(HapticPrimitive::kMe);
  out["d"] = column(HapticPrimitive::kDe);
  out["k"] = column(HapticPrimitive::kKe);
  out["storage"] = column(HapticPrimitive::kStorage);
  out["power_port"] = column(HapticPrimitive::kPowerPort);
  out["power_reference"] = column(HapticPrimitive::kPowerReference);
  out["power_dissipated"] = column(HapticPrimitive::kPowerDissipated);
  out["power_gain"] = column(HapticPrimitive::kPowerGain);
  out["power_numerical"] = column(HapticPrimitive::kPowerNumerical);
  out["tank"] = column(HapticPrimitive::kTank);
  return out;
}

void bind_haptic_primitive(py::module_& m) {
  py::class_<SettleParams> settle(
      m, "SettleParams",
      "The settle phase at the end of a haptic primitive (beyond the paper; enabled False: the "
      "paper's primitive): once the reference has ended, b' = gain e (|b| <= max_force) is added to "
      "the wrench reference until |e| < tolerance or duration has passed (docs/control.md).");
  settle.def(py::init<>())
      .def_readwrite("enabled", &SettleParams::enabled, "settle (False: the paper's primitive)")
      .def_readwrite("gain", &SettleParams::gain, "b' per metre of error [N/(m s)]")
      .def_readwrite("max_force", &SettleParams::max_force, "bound on |b| [N]")
      .def_readwrite("tolerance", &SettleParams::tolerance, "settled once |e| is below [m]")
      .def_readwrite("duration", &SettleParams::duration, "at most this long after the reference's end [s]")
      .def(
          "validate", [](const SettleParams& p) { p.validate("SettleParams"); },
          "ParameterError naming the field unless gain, max_force, tolerance, duration are > 0");
  settle.def("__copy__", [](const SettleParams& self) { return SettleParams(self); })
      .def("__deepcopy__", [](const SettleParams& self, py::dict) { return SettleParams(self); },
           py::arg("memo"));

  py::class_<HapticPrimitive>(m, "HapticPrimitive",
                              "The haptic control primitive: a reference tracked by the variable "
                              "admittance with the time-warped index tau (Sec. III-A).")
      .def(py::init<Trajectory, const AdmittanceParams&, const TimeWarp&, std::size_t, const SettleParams&>(),
           py::arg("trajectory"), py::arg("params"), py::arg("time_warp"),
           py::arg("log_capacity") = 0, py::arg("settle") = SettleParams())
      .def(
          "reset",
          [](HapticPrimitive& self, const Array& pose, const std::optional<Array>& twist) {
            const Vector7 p = vector_arg<7>(pose, "HapticPrimitive.reset", "pose");
            const Vector6 t = twist ? vector_arg<6>(*twist, "HapticPrimitive.reset", "twist")
                                    : Vector6::Zero();
            if (self.reset(p, t) != Status::Ok) {
              const std::string fault = self.fault();
              throw_invalid_sample("HapticPrimitive.reset", fault,
                                   fault == "pose" ? py::handle(pose) : py::handle(*twist));
            }
          },
          py::arg("pose"), py::arg("twist") = py::none(),
          "Admittance to pose (7,) at twist (6,), tau = 0, log cleared.")
      .def(
          "step",
          [](HapticPrimitive& self, const Array& wrench, double dt) {
            Vector7 pose_cmd;
            const Status status =
                self.step(vector_arg<6>(wrench, "HapticPrimitive.step", "wrench"), dt, pose_cmd);
            if (status == Status::InvalidInput) {
              const std::string fault = self.fault();
              throw_invalid_sample("HapticPrimitive.step", fault,
                                   fault == "wrench" ? py::object(wrench) : py::object(py::float_(dt)));
            }
            return pose_cmd;
          },
          py::arg("wrench"), py::arg("dt"),
          "One period dt [s] with the measured external wrench (6,) -> pose command (7,).")
      .def_property(
          "reference_offset", [](const HapticPrimitive& self) -> Vector3 { return self.reference_offset(); },
          [](HapticPrimitive& self, const Array& offset) {
            const Vector3 o = vector_arg<3>(offset, "HapticPrimitive", "reference_offset");
            if (self.set_reference_offset(o) != Status::Ok) {
              throw_invalid_sample("HapticPrimitive.reference_offset", "offset", py::handle(offset));
            }
          },
          "(3,) every reference position moves by this [m] from the next step (kept by reset)")
      .def_property_readonly("tau", &HapticPrimitive::tau, "index into the reference [samples]")
      .def_property_readonly("finished", &HapticPrimitive::finished,
                             "the reference is done and, with the settle phase, the phase has ended")
      .def_property_readonly("reference_done", &HapticPrimitive::reference_done,
                             "tau has reached the last sample of the reference")
      .def_property_readonly("settle_force", [](const HapticPrimitive& self) -> Vector3 { return self.settle_force(); },
                             "(3,) the settle phase's wrench offset b [N] (zero before the phase)")
      .def_property_readonly("settle_time", &HapticPrimitive::settle_time, "time spent settling [s]")
      .def_property_readonly("settle", [](const HapticPrimitive& self) { return self.settle(); })
      .def_property_readonly("time", &HapticPrimitive::time, "time since reset [s]")
      .def_property_readonly("pose_d", copy_of(&HapticPrimitive::pose_d), "reference pose (7,) of the last step")
      .def_property_readonly("wrench_d", copy_of(&HapticPrimitive::wrench_d),
                             "reference wrench (6,) of the last step")
      .def_property_readonly("pose", copy_of(&HapticPrimitive::pose), "current pose command (7,)")
      .def_property_readonly("error", [](const HapticPrimitive& self) {
        return self.admittance().error();
      }, "error [e, e_r] (6,) of the last step")
      .def_property_readonly("admittance", &HapticPrimitive::admittance,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("trajectory", &HapticPrimitive::trajectory,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("log_dropped", &HapticPrimitive::log_dropped,
                             "steps not logged because the log was full")
      .def_property_readonly(
          "log",
          [](const HapticPrimitive& self) { return haptic_log_dict(self); },
          "dict of arrays, one row per logged step: time (n,) [s], tau (n,) [samples] after the "
          "step, e (n, 3) [m], e_norm (n,) [m], m, d, k (n,) along e [kg, Ns/m, N/m]; the energy "
          "account (VariableAdmittance.energy, docs/control.md): storage (n,) [J], power_port, "
          "power_reference, power_dissipated, power_gain, power_numerical (n,) [W], tank (n,) [J] "
          "(NaN when passivity is 'off')");

  m.def(
      "time_haptic_primitive_steps",
      [](HapticPrimitive& primitive, const Array& wrench, double dt, std::int64_t n) {
        const Vector6 w = vector_arg<6>(wrench, "time_haptic_primitive_steps", "wrench");
        py::gil_scoped_release release;
        return time_haptic_primitive_steps(primitive, w, dt, n);
      },
      py::arg("primitive"), py::arg("wrench"), py::arg("dt"), py::arg("n"),
      "Runs n steps in C++ (GIL released) and returns the elapsed time [ns]; for benchmarks.");
}

}  // namespace dlomimic::bindings
