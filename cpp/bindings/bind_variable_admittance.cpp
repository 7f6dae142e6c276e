#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/control/variable_admittance.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

py::dict energy_dict(const EnergyAccount& energy) {
  py::dict out;
  out["storage"] = energy.storage;
  out["storage_previous"] = energy.storage_previous;
  out["power_port"] = energy.power_port;
  out["power_reference"] = energy.power_reference;
  out["power_dissipated"] = energy.power_dissipated;
  out["power_gain"] = energy.power_gain;
  out["power_numerical"] = energy.power_numerical;
  out["tank"] = energy.tank;
  out["withheld"] = energy.withheld;
  return out;
}

void bind_variable_admittance(py::module_& m) {
  py::class_<VariableAdmittance>(m, "VariableAdmittance",
                                 "The variable admittance of eq. (1): wrench error -> pose command.")
      .def(py::init<const AdmittanceParams&>(), py::arg("params"))
      .def(
          "reset",
          [](VariableAdmittance& self, const Array& pose, const std::optional<Array>& twist) {
            const Vector7 p = vector_arg<7>(pose, "VariableAdmittance.reset", "pose");
            const Vector6 t = twist ? vector_arg<6>(*twist, "VariableAdmittance.reset", "twist")
                                    : Vector6::Zero();
            if (self.reset(p, t) != Status::Ok) {
              const std::string fault = self.fault();
              throw_invalid_sample("VariableAdmittance.reset", fault,
                                   fault == "pose" ? py::handle(pose) : py::handle(*twist));
            }
          },
          py::arg("pose"), py::arg("twist") = py::none(),
          "State to pose (7,) [x y z qw qx qy qz] moving with twist (6,) [m/s, rad/s] (default 0).")
      .def(
          "step",
          [](VariableAdmittance& self, const Array& pose_d, const Array& wrench_d,
             const Array& wrench, double dt) {
            const char* where = "VariableAdmittance.step";
            Vector7 pose_cmd;
            const Status status = self.step(vector_arg<7>(pose_d, where, "pose_d"),
                                            vector_arg<6>(wrench_d, where, "wrench_d"),
                                            vector_arg<6>(wrench, where, "wrench"), dt, pose_cmd);
            if (status != Status::Ok) {
              const std::string fault = self.fault();
              const py::object value = fault == "pose_d"     ? py::object(pose_d)
                                       : fault == "wrench_d" ? py::object(wrench_d)
                                       : fault == "wrench"   ? py::object(wrench)
                                                             : py::object(py::float_(dt));
              throw_invalid_sample(where, fault, value);
            }
            return pose_cmd;
          },
          py::arg("pose_d"), py::arg("wrench_d"), py::arg("wrench"), py::arg("dt"),
          "One period dt [s]: reference pose_d (7,), wrench_d (6,), measured external wrench (6,) "
          "-> next pose command (7,).")
      .def_property_readonly("pose", copy_of(&VariableAdmittance::pose), "current pose command (7,)")
      .def_property_readonly("twist", copy_of(&VariableAdmittance::twist),
                             "absolute twist (6,) [m/s, rad/s], base frame")
      .def_property_readonly("error", copy_of(&VariableAdmittance::error),
                             "error [e, e_r] (6,) of the last step [m, rad]")
      .def_property_readonly(
          "gains",
          [](const VariableAdmittance& self) {
            const AdaptedGains& g = self.gains();
            return py::make_tuple(g.M(), g.D(), g.K());
          },
          "(M, D, K), each (3, 3), of the last step")
      .def_property_readonly("params", &VariableAdmittance::params)
      .def_property_readonly(
          "energy", [](const VariableAdmittance& self) { return energy_dict(self.energy()); },
          "energy account of the last step (docs/control.md): storage, storage_previous, withheld "
          "[J], power_port, power_reference, power_dissipated, power_gain, power_numerical [W], "
          "tank [J] (NaN when passivity is 'off')")
      .def_property_readonly("mass", copy_of(&VariableAdmittance::mass),
                             "translational mass (3, 3) the last step rendered [kg]");

}

}  // namespace dlomimic::bindings
