// dlomimic.ArmState (robot/robot_interface.hpp): what the robot senses of one arm per cycle.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_robot_interface(py::module_& m) {
  py::class_<ArmState>(m, "ArmState", "Sensed state of one arm at a control cycle (base frame).")
      .def(py::init<>())
      .def_readonly("pose", &ArmState::pose, "(7,) end-effector pose [x y z qw qx qy qz] [m]")
      .def_readonly("wrench", &ArmState::wrench,
                    "(6,) external wrench ON the end-effector, gripper weight compensated [N, Nm]")
      .def_readonly("q", &ArmState::q, "(7,) joint positions [rad]")
      .def_readonly("qd", &ArmState::qd, "(7,) joint velocities [rad/s]")
      .def_readonly("gripper_opening", &ArmState::gripper_opening, "distance between the fingers [m]")
      .def_readonly("gripper_command", &ArmState::gripper_command, "0 = open, > 0 = closing force [N]")
      .def_readonly("grasp_point", &ArmState::grasp_point,
                    "arc length of the tube held by the fingers [m]; 0 = not holding")
      .def("__repr__", [](const ArmState& s) {
        return "ArmState(pose=" + py::repr(py::cast(s.pose)).cast<std::string>() +
               ", grasp_point=" + std::to_string(s.grasp_point) + ")";
      });
}

}  // namespace dlomimic::bindings
