#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/sim/sim_robot.hpp"
#include "dlomimic/teleop/teleop_session.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

// The Python TeleopSession owns the simulated robot it drives (SimRobot over the given Simulator).
struct PyTeleopSession {
  std::unique_ptr<sim::SimRobot> robot;
  std::unique_ptr<TeleopSession> session;
  Status last = Status::Ok;
};

void raise_for(const PyTeleopSession& s) {
  if (s.last == Status::SafetyStop) throw SafetyError(s.session->fault());
  if (s.last == Status::PhysicsError) throw SimulationError(s.session->fault());
}

}  // namespace

void bind_teleop_session(py::module_& m) {
  py::class_<HandParams>(m, "HandParams", "The operator's hand: an impedance on the master handle.")
      .def(py::init([](double k, double d, double kr, double dr, double fmax, double tmax,
                       double reflex) {
             HandParams h{k, d, kr, dr, fmax, tmax, reflex};
             h.validate();
             return h;
           }),
           py::arg("stiffness") = HandParams().stiffness, py::arg("damping") = HandParams().damping,
           py::arg("rotational_stiffness") = HandParams().rotational_stiffness,
           py::arg("rotational_damping") = HandParams().rotational_damping,
           py::arg("max_force") = HandParams().max_force, py::arg("max_torque") = HandParams().max_torque,
           py::arg("reflex_force") = HandParams().reflex_force,
           "K_h [N/m], D_h [Ns/m], K_hr [Nm/rad], D_hr [Nms/rad], force/torque bounds [N, Nm], "
           "reflex_force [N] (the hand gives way above it).")
      .def_readonly("stiffness", &HandParams::stiffness)
      .def_readonly("damping", &HandParams::damping)
      .def_readonly("rotational_stiffness", &HandParams::rotational_stiffness)
      .def_readonly("rotational_damping", &HandParams::rotational_damping)
      .def_readonly("max_force", &HandParams::max_force)
      .def_readonly("max_torque", &HandParams::max_torque)
      .def_readonly("reflex_force", &HandParams::reflex_force);

  py::class_<PyTeleopSession>(
      m, "TeleopSession",
      "The 1 kHz teleoperation loop on a simulated robot: per arm a hand model (minimum-jerk "
      "intended pose + impedance) drives a BilateralCoupling whose slave command goes to the "
      "robot; run(n) returns the recorded block as a dict of the demonstration streams.")
      .def(py::init([](sim::Simulator& simulator, const BilateralCouplingParams& coupling,
                       const HandParams& hand, int block_capacity, std::uint64_t seed,
                       double wrench_filter_hz) {
             auto s = std::make_unique<PyTeleopSession>();
             sim::SimRobotParams rp;
             rp.seed = seed;
             s->robot = std::make_unique<sim::SimRobot>(simulator, rp);
             TeleopSessionParams tp;
             tp.coupling = coupling;
             tp.hand = hand;
             tp.block_capacity = block_capacity;
             tp.wrench_filter_hz = wrench_filter_hz;
             s->session = std::make_unique<TeleopSession>(*s->robot, tp, simulator.base_pose());
             return s;
           }),
           py::arg("simulator"), py::arg("coupling") = BilateralCouplingParams(),
           py::arg("hand") = HandParams(), py::arg("block_capacity") = 1000, py::arg("seed") = 0,
           py::arg("wrench_filter_hz") = TeleopSessionParams().wrench_filter_hz,
           py::keep_alive<1, 2>(),
           "Drives `simulator` through a SimRobot (seed: its testbed-estimate noise); the measured "
           "wrench enters the coupling through a first-order low-pass of wrench_filter_hz [Hz].")
      .def("reset",
           [](PyTeleopSession& s) {
             s.robot->reset();
             s.session->reset();
             s.last = Status::Ok;
           },
           "Robot and session from the simulator's current state.")
      .def("move_to",
           [](PyTeleopSession& s, const std::string& arm, const Array& pose, double duration) {
             s.session->move_to(arm_from_name(arm), vector_arg<7>(pose, "TeleopSession.move_to", "pose"),
                                duration);
           },
           py::arg("arm"), py::arg("pose"), py::arg("duration"),
           "Intended pose (7,) reached along a minimum-jerk path in `duration` [s].")
      .def("set_push",
           [](PyTeleopSession& s, const std::string& arm, const Array& wrench) {
             s.session->set_push(arm_from_name(arm), vector_arg<6>(wrench, "TeleopSession.set_push", "wrench"));
           },
           py::arg("arm"), py::arg("wrench"), "Deliberate hand wrench (6,) [N, Nm] added to the impedance.")
      .def("set_gripper",
           [](PyTeleopSession& s, const std::string& arm, double force) {
             s.session->set_gripper(arm_from_name(arm), force);
           },
           py::arg("arm"), py::arg("force"), "0 opens, > 0 closes with that force [N].")
      .def("run",
           [](PyTeleopSession& s, int n, bool raise_on_fault) {
             {
               py::gil_scoped_release release;
               s.last = s.session->run(n);
             }
             py::dict d = block_dict(s.session->block());
             if (raise_on_fault) raise_for(s);
             return d;
           },
           py::arg("n"), py::arg("raise_on_fault") = true,
           "Runs min(n, block_capacity) 1 kHz cycles (GIL released) and returns the recorded block "
           "{'t': (n,), 'left/pose': (n, 7), ...} (DemonstrationWriter.append_block's keys). A "
           "safety stop or physics error raises SafetyError / SimulationError (unless "
           "raise_on_fault=False; then see `status`).")
      .def("replay",
           [](PyTeleopSession& s, const Array& lp, const Array& rp, const Array& lg, const Array& rg,
              bool raise_on_fault) {
             const auto n = lp.ndim() == 2 ? lp.shape(0) : -1;
             auto check = [&](const Array& a, int cols, const char* name) {
               const bool ok = cols ? (a.ndim() == 2 && a.shape(0) == n && a.shape(1) == cols)
                                    : (a.ndim() == 1 && a.shape(0) == n);
               if (!ok || n < 0) {
                 throw ParameterError(std::string("TeleopSession.replay: ") + name + " must have shape (" +
                                      std::to_string(n) + (cols ? ", " + std::to_string(cols) : std::string(",")) +
                                      "), got " + shape_of(a));
               }
             };
             check(lp, 7, "left_pose");
             check(rp, 7, "right_pose");
             check(lg, 0, "left_gripper");
             check(rg, 0, "right_gripper");
             using MapPose = Eigen::Map<const RowMatrix7>;
             using MapVec = Eigen::Map<const Eigen::VectorXd>;
             {
               py::gil_scoped_release release;
               s.last = s.session->replay(MapPose(lp.data(), n, 7), MapPose(rp.data(), n, 7),
                                          MapVec(lg.data(), n), MapVec(rg.data(), n));
             }
             py::dict d = block_dict(s.session->block());
             if (raise_on_fault) raise_for(s);
             return d;
           },
           py::arg("left_pose"), py::arg("right_pose"), py::arg("left_gripper"),
           py::arg("right_gripper"), py::arg("raise_on_fault") = true,
           "Open loop: commands the rows directly (n <= block_capacity), returns the recorded block.")
      .def_property_readonly("status", [](const PyTeleopSession& s) { return s.last; })
      .def_property_readonly("fault", [](const PyTeleopSession& s) { return s.session->fault(); })
      .def_property_readonly("time", [](const PyTeleopSession& s) { return s.session->time(); }, "[s]")
      .def("reflexes", [](const PyTeleopSession& s, const std::string& arm) { return s.session->reflexes(arm_from_name(arm)); },
           "how often the hand's reflex fired on the arm since reset()")
      .def("moving", [](const PyTeleopSession& s, const std::string& arm) { return s.session->moving(arm_from_name(arm)); })
      .def("intended_pose", [](const PyTeleopSession& s, const std::string& arm) { return s.session->intended_pose(arm_from_name(arm)); })
      .def("hand_wrench", [](const PyTeleopSession& s, const std::string& arm) { return s.session->hand_wrench(arm_from_name(arm)); },
           "(6,) hand wrench on the master handle of the last cycle [N, Nm]")
      .def("master_pose", [](const PyTeleopSession& s, const std::string& arm) { return s.session->coupling(arm_from_name(arm)).state().master_pose; })
      .def("slave_command", [](const PyTeleopSession& s, const std::string& arm) { return s.session->coupling(arm_from_name(arm)).state().slave_command; })
      .def("feedback", [](const PyTeleopSession& s, const std::string& arm) { return s.session->coupling(arm_from_name(arm)).state().feedback; },
           "(6,) wrench the master device applies to the hand [N, Nm]")
      .def("pose", [](const PyTeleopSession& s, const std::string& arm) { return s.robot->state(arm_from_name(arm)).pose; },
           "(7,) sensed end-effector pose, base frame")
      .def("wrench", [](const PyTeleopSession& s, const std::string& arm) { return s.robot->state(arm_from_name(arm)).wrench; },
           "(6,) sensed wrench [N, Nm]")
      .def("grasp_point", [](const PyTeleopSession& s, const std::string& arm) { return s.robot->state(arm_from_name(arm)).grasp_point; }, "[m]")
      .def("gripper_opening", [](const PyTeleopSession& s, const std::string& arm) { return s.robot->state(arm_from_name(arm)).gripper_opening; }, "[m]")
      .def("clear_safety_stop", [](PyTeleopSession& s, const std::string& arm) { s.robot->clear_safety_stop(arm_from_name(arm)); s.session->reset(); });
}

}  // namespace dlomimic::bindings
