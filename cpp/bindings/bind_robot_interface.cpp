// dlomimic.ArmState and dlomimic.RobotInterface (robot/robot_interface.hpp): the robot boundary,
// subclassable in Python through the trampoline in robot_trampoline.hpp.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <limits>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/robot/robot_interface.hpp"
#include "robot_trampoline.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

void bind_robot_interface(py::module_& m) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  py::class_<ArmState>(m, "ArmState", "Sensed state of one arm at a control cycle (base frame).")
      .def(py::init([](const Array& pose, const Array& wrench, py::object q, py::object qd,
                       double gripper_opening, double gripper_command, double grasp_point) {
             ArmState s;
             s.pose = vector_arg<7>(pose, "ArmState", "pose");
             s.wrench = vector_arg<6>(wrench, "ArmState", "wrench");
             s.q = q.is_none() ? Vector7d::Constant(std::numeric_limits<double>::quiet_NaN())
                               : Vector7d(vector_arg<7>(q.cast<Array>(), "ArmState", "q"));
             s.qd = qd.is_none() ? Vector7d::Constant(std::numeric_limits<double>::quiet_NaN())
                                 : Vector7d(vector_arg<7>(qd.cast<Array>(), "ArmState", "qd"));
             s.gripper_opening = gripper_opening;
             s.gripper_command = gripper_command;
             s.grasp_point = grasp_point;
             return s;
           }),
           py::kw_only(), py::arg("pose") = Eigen::VectorXd((Eigen::VectorXd(7) << 0, 0, 0, 1, 0, 0, 0).finished()),
           py::arg("wrench") = Eigen::VectorXd(Eigen::VectorXd::Zero(6)), py::arg("q") = py::none(),
           py::arg("qd") = py::none(), py::arg("gripper_opening") = 0.0, py::arg("gripper_command") = 0.0,
           py::arg("grasp_point") = nan,
           "ArmState(*, pose=(7,) [x y z qw qx qy qz] [m], wrench=(6,) [N, Nm], q=(7,) [rad], "
           "qd=(7,) [rad/s], gripper_opening [m], gripper_command [N], grasp_point [m]). "
           "Not measured: q, qd default to NaN, grasp_point defaults to NaN (the Grasp and "
           "Support checks then use the gripper opening, TaskRunnerParams.grip_check). Wrong "
           "shapes raise ParameterError naming the field.")
      .def_property("pose", copy_of(&ArmState::pose), assign_to(&ArmState::pose), "(7,) end-effector pose [x y z qw qx qy qz] [m]")
      .def_property("wrench", copy_of(&ArmState::wrench), assign_to(&ArmState::wrench),
                     "(6,) external wrench ON the end-effector, gripper weight compensated [N, Nm]")
      .def_property("q", copy_of(&ArmState::q), assign_to(&ArmState::q), "(7,) joint positions [rad] (NaN: not measured)")
      .def_property("qd", copy_of(&ArmState::qd), assign_to(&ArmState::qd), "(7,) joint velocities [rad/s] (NaN: not measured)")
      .def_readwrite("gripper_opening", &ArmState::gripper_opening, "distance between the fingers [m]")
      .def_readwrite("gripper_command", &ArmState::gripper_command, "0 = open, > 0 = closing force [N]")
      .def_readwrite("grasp_point", &ArmState::grasp_point,
                     "arc length of the tube held by the fingers [m]; 0 = not holding; NaN = not "
                     "measured")
      .def("__repr__", [](const ArmState& s) {
        return "ArmState(pose=" + py::repr(py::cast(s.pose)).cast<std::string>() +
               ", gripper_opening=" + py::repr(py::float_(s.gripper_opening)).cast<std::string>() +
               ", grasp_point=" + py::repr(py::float_(s.grasp_point)).cast<std::string>() + ")";
      });

  py::class_<RobotInterface, PyRobotInterface, std::shared_ptr<RobotInterface>>(
      m, "RobotInterface",
      "The one interface between the primitives and a robot, one call per control period. "
      "Subclass it in Python (call super().__init__()) and implement time() [s], period() [s], "
      "state(arm) -> ArmState, testbed_pose_estimate() -> (7,), command_pose(arm, pose (7,)), "
      "command_gripper(arm, force [N]), step() and fault() -> str; arms are 'left' / 'right'. "
      "command_* and step return None (Ok), False (rejected) or a dlomimic.core.Status; an exception "
      "ends run_plan with 'robot_fault'. C++ backends (SimRobot) derive from it in C++.")
      .def(py::init<>())
      .def("time", &RobotInterface::time, "time since the start of the session [s]")
      .def("period", &RobotInterface::period, "control period [s]")
      .def(
          "state", [](const RobotInterface& r, const std::string& arm) { return r.state(arm_from_name(arm)); },
          py::arg("arm"), "ArmState of the arm at the current cycle (a copy)")
      .def("testbed_pose_estimate", &RobotInterface::testbed_pose_estimate,
           "(7,) the robot's estimate of the testbed pose in its base frame")
      .def(
          "command_pose",
          [](RobotInterface& r, const std::string& arm, const Array& pose) {
            return r.command_pose(arm_from_name(arm), vector_arg<7>(pose, "RobotInterface.command_pose", "pose"));
          },
          py::arg("arm"), py::arg("pose"), "commands the end-effector pose (7,) (base frame) -> Status")
      .def(
          "command_gripper",
          [](RobotInterface& r, const std::string& arm, double force) {
            return r.command_gripper(arm_from_name(arm), force);
          },
          py::arg("arm"), py::arg("force"), "0 opens, > 0 closes with that force [N] -> Status")
      .def("step", &RobotInterface::step, py::call_guard<py::gil_scoped_release>(),
           "advances one control period -> Status")
      .def("fault", &RobotInterface::fault, "why the last step was not Ok ('' if it was)");
}

}  // namespace dlomimic::bindings
