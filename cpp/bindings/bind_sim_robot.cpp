// dlomimic.sim.CartesianControllerParams and dlomimic.sim.SimRobot (sim/sim_robot.hpp): Python
// scripts drive the simulated robot through the same interface the C++ primitives use.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/cartesian_controller.hpp"
#include "dlomimic/sim/sim_robot.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

using sim::SimRobot;

// Raises the Python exception that a non-Ok status of the robot stands for.
void raise_for(Status status, const SimRobot& robot) {
  switch (status) {
    case Status::Ok:
      return;
    case Status::SafetyStop:
      throw SafetyError(robot.fault());
    case Status::PhysicsError:
      throw SimulationError(robot.fault());
    default:
      throw Error(std::string("SimRobot: unexpected status ") + to_string(status) + ": " +
                  robot.fault());
  }
}

}  // namespace

void bind_sim_robot(py::module_& m) {
  py::class_<sim::CartesianControllerParams>(
      m, "CartesianControllerParams",
      "Cartesian control of one arm: IK parameters, tracking gain, anti-windup.")
      .def(py::init<>())
      .def_readwrite("ik", &sim::CartesianControllerParams::ik, "DifferentialIkParams")
      .def_readwrite("tracking_gain", &sim::CartesianControllerParams::tracking_gain,
                     "correction rate K of the measured pose error [1/s]")
      .def_readwrite("max_joint_lead", &sim::CartesianControllerParams::max_joint_lead,
                     "bound on |q_target - q| per joint [rad]")
      .def_readwrite("limit_clearance", &sim::CartesianControllerParams::limit_clearance,
                     "targets stay this far inside the joint limits [rad]");

  m.attr("TESTBED_NOISE") = sim::SimRobotParams().testbed_noise;  // Sec. IV-B, once: sim_robot.hpp

  py::class_<SimRobot, RobotInterface, std::shared_ptr<SimRobot>>(
      m, "SimRobot",
      "The simulated robot (RobotInterface): commanded end-effector poses (base frame) -> "
      "rate limits -> differential IK -> joint servos -> physics, at the simulator's 1 kHz, with "
      "the safety layer. Arms are 'left' / 'right'. A contact force beyond the limit stops the "
      "arm and raises dlomimic.SafetyError naming the arm, the force and the time; the arm stays "
      "held (every step raises) until clear_safety_stop(arm). A dlomimic.RobotInterface: "
      "time(), period(), fault() and testbed_pose_estimate() come from it; run_plan drives it.")
      .def(py::init([](sim::Simulator& simulator, const SafetyLimits* limits,
                       const sim::CartesianControllerParams* control, double testbed_noise,
                       std::uint64_t seed) {
             sim::SimRobotParams p;
             if (limits) p.limits = *limits;
             if (control) p.control = *control;
             p.testbed_noise = testbed_noise;
             p.seed = seed;
             return new SimRobot(simulator, p);
           }),
           py::arg("simulator"), py::arg("limits") = nullptr, py::arg("control") = nullptr,
           py::arg("testbed_noise") = sim::SimRobotParams().testbed_noise, py::arg("seed") = 0,
           py::keep_alive<1, 2>(),
           "SimRobot(simulator, limits=SafetyLimits(), control=CartesianControllerParams(), "
           "testbed_noise=TESTBED_NOISE [m], seed=0). The simulator is kept alive by the robot.")
      .def_property_readonly("limits", [](const SimRobot& r) { return r.params().limits; },
                             "SafetyLimits (a copy)")
      .def_property_readonly("simulator", &SimRobot::simulator, py::return_value_policy::reference_internal)
      .def_property_readonly("lockstep", [](const SimRobot&) { return true; },
                             "True: the simulation advances only when stepped (run_plan's overrun policy, "
                             "dlomimic.overrun_policy)")
      .def(
          "state", [](const SimRobot& r, const std::string& arm) { return r.state(arm_from_name(arm)); },
          py::arg("arm"), "ArmState of the arm at the current cycle (a copy)")
      .def(
          "command_pose",
          [](SimRobot& r, const std::string& arm, const Array& pose) {
            const Arm a = arm_from_name(arm);
            const Vector7 v = vector_arg<7>(pose, "SimRobot.command_pose", "pose", " [x y z qw qx qy qz]");
            const Status s = r.command_pose(a, v);
            if (s == Status::InvalidInput) {
              std::ostringstream msg;
              msg << "SimRobot.command_pose: pose must be finite with a unit quaternion "
                     "(|q| within 1e-3 of 1), got ["
                  << v.transpose() << "]";
              throw InvalidSample(msg.str());
            }
            raise_for(s, r);
          },
          py::arg("arm"), py::arg("pose"),
          "Commands the end-effector pose (7,) [x y z qw qx qy qz] (base frame); held until the "
          "next command. NaN/Inf or a non-unit quaternion raise InvalidSample (command kept); a "
          "safety-stopped arm raises SafetyError.")
      .def(
          "command_gripper",
          [](SimRobot& r, const std::string& arm, double force) {
            const Arm a = arm_from_name(arm);
            if (!std::isfinite(force)) {
              throw InvalidSample("SimRobot.command_gripper: force must be finite, got " +
                                  std::to_string(force));
            }
            if (force < 0.0) {
              throw ParameterError("SimRobot.command_gripper: force must be >= 0 N (0 = open), got " +
                                   std::to_string(force));
            }
            raise_for(r.command_gripper(a, force), r);
          },
          py::arg("arm"), py::arg("force"), "0 opens the gripper, > 0 closes it with that force [N]")
      .def(
          "step",
          [](SimRobot& r) {
            Status s;
            {
              py::gil_scoped_release release;
              s = r.step();
            }
            raise_for(s, r);
          },
          "One control cycle; raises SafetyError / SimulationError when it is not Ok.")
      .def(
          "run",
          [](SimRobot& r, int n_steps) {
            if (n_steps < 0) {
              throw ParameterError("SimRobot.run: n_steps must be >= 0, got " + std::to_string(n_steps));
            }
            Status s;
            {
              py::gil_scoped_release release;
              s = r.run(n_steps);
            }
            raise_for(s, r);
          },
          py::arg("n_steps"),
          "Runs n_steps control cycles holding the last commands (GIL released); stops at and "
          "raises for the first cycle that is not Ok.")
      .def(
          "profile",
          [](const SimRobot& r) {
            const auto& p = r.profile();
            py::dict out;
            out["cycles"] = p.cycles;
            out["control_s"] = p.control_s;
            out["physics_s"] = p.physics_s;
            out["sense_s"] = p.sense_s;
            return out;
          },
          "Where the cycles went since construction or clear_profile(): cycles, control_s (Cartesian "
          "control: FK, IK), physics_s (Simulator.step), sense_s (sensing, safety check) [s]")
      .def("clear_profile", &SimRobot::clear_profile)
      .def("reset", &SimRobot::reset,
           "Re-initialises from the simulator's state (call after Simulator.reset/restore).")
      .def(
          "stopped", [](const SimRobot& r, const std::string& arm) { return r.stopped(arm_from_name(arm)); },
          py::arg("arm"), "True while the arm is held by a safety stop")
      .def(
          "clear_safety_stop",
          [](SimRobot& r, const std::string& arm) { r.clear_safety_stop(arm_from_name(arm)); },
          py::arg("arm"), "Releases a safety-stopped arm; its command becomes its current pose.")
      .def(
          "commanded_pose",
          [](const SimRobot& r, const std::string& arm) {
            return r.controller(arm_from_name(arm)).commanded_pose().to_vector();
          },
          py::arg("arm"), "(7,) the last accepted pose command (base frame)")
      .def(
          "limited_target",
          [](const SimRobot& r, const std::string& arm) {
            return r.controller(arm_from_name(arm)).limited_target().to_vector();
          },
          py::arg("arm"), "(7,) the rate-limited target the IK tracks (base frame)")
      .def(
          "joint_targets",
          [](const SimRobot& r, const std::string& arm) {
            return r.controller(arm_from_name(arm)).joint_targets();
          },
          py::arg("arm"), "(7,) joint servo targets from the IK [rad]")
      .def(
          "joint_limits",
          [](const SimRobot& r, const std::string& arm) {
            const auto& c = r.controller(arm_from_name(arm));
            return py::make_tuple(c.lower_limits(), c.upper_limits());
          },
          py::arg("arm"), "((7,), (7,)) lower and upper joint limits [rad]");
}

}  // namespace dlomimic::bindings
