// dlomimic.SafetyLimits and dlomimic.DifferentialIkParams (robot/safety.hpp, robot/differential_ik.hpp).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/robot/differential_ik.hpp"
#include "dlomimic/robot/safety.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_safety(py::module_& m) {
  py::class_<SafetyLimits>(m, "SafetyLimits",
                           "Limits the safety layer enforces on every commanded motion of an arm: "
                           "speeds/accelerations saturate the command, a contact force beyond "
                           "`contact_force` stops the arm (dlomimic.SafetyError).")
      .def(py::init([](py::kwargs kwargs) {
             SafetyLimits l;
             py::object self = py::cast(l);
             for (auto item : kwargs) {
               const std::string key = py::str(item.first);
               if (!py::hasattr(self, key.c_str())) {
                 throw ParameterError("SafetyLimits: unknown field '" + key +
                                      "'; valid fields are linear_speed, angular_speed, "
                                      "linear_acceleration, angular_acceleration, joint_velocity, "
                                      "contact_force");
               }
               self.attr(key.c_str()) = item.second;
             }
             l = self.cast<SafetyLimits>();
             validate(l);
             return l;
           }),
           "SafetyLimits(**fields); every field finite and > 0, else ParameterError.")
      .def_readwrite("linear_speed", &SafetyLimits::linear_speed, "commanded translation speed limit [m/s]")
      .def_readwrite("angular_speed", &SafetyLimits::angular_speed, "commanded rotation speed limit [rad/s]")
      .def_readwrite("linear_acceleration", &SafetyLimits::linear_acceleration,
                     "commanded translation acceleration limit [m/s^2]")
      .def_readwrite("angular_acceleration", &SafetyLimits::angular_acceleration,
                     "commanded rotation acceleration limit [rad/s^2]")
      .def_property("joint_velocity", copy_of(&SafetyLimits::joint_velocity), assign_to(&SafetyLimits::joint_velocity),
                     "(7,) commanded joint velocity limits [rad/s]")
      .def_readwrite("contact_force", &SafetyLimits::contact_force,
                     "stop threshold on the norm of the sensed F/T force [N]")
      .def("validate", [](const SafetyLimits& l) { validate(l); }, "Raises ParameterError if a limit is bad.")
      .def("__repr__", [](const SafetyLimits& l) {
        std::ostringstream s;
        s << "SafetyLimits(linear_speed=" << l.linear_speed << ", angular_speed=" << l.angular_speed
          << ", linear_acceleration=" << l.linear_acceleration
          << ", angular_acceleration=" << l.angular_acceleration << ", joint_velocity=["
          << l.joint_velocity.transpose() << "], contact_force=" << l.contact_force << ")";
        return s.str();
      });

  py::class_<DifferentialIkParams>(m, "DifferentialIkParams",
                                   "Damped least squares IK: adaptive damping, null-space posture "
                                   "and joint-limit avoidance.")
      .def(py::init<>())
      .def_readwrite("damping_max", &DifferentialIkParams::damping_max, "lambda_max at a singularity [m]")
      .def_readwrite("singular_threshold", &DifferentialIkParams::singular_threshold,
                     "damping starts when sigma_min < this [m]")
      .def_readwrite("posture_gain", &DifferentialIkParams::posture_gain, "null-space pull to the preferred posture [1/s]")
      .def_readwrite("limit_margin", &DifferentialIkParams::limit_margin, "joint-limit avoidance zone [rad]")
      .def_readwrite("limit_gain", &DifferentialIkParams::limit_gain, "push out of the avoidance zone [1/s]");
}

}  // namespace dlomimic::bindings
