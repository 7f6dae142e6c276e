// dlomimic._core.remote (remote/remote_robot.hpp, remote/protocol.hpp): the C++ client of a robot
// in another process, and the server's per-cycle step (the wire format packed in C++ on both sides).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/remote/protocol.hpp"
#include "dlomimic/remote/remote_robot.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

using remote::RemoteRobot;

void bind_remote(py::module_& m) {
  m.attr("PROTOCOL_VERSION") = remote::kVersion;
  m.attr("HEADER_SIZE") = remote::kHeaderSize;
  m.attr("COMMAND_SIZE") = remote::kCommandSize;
  m.attr("STATE_SIZE") = remote::kStateFixedSize;
  m.attr("HELLO_INFO_SIZE") = remote::kHelloInfoSize;
  m.attr("STATUS_SIZE") = remote::kStatusSize;
  m.attr("CAPTURE_INFO_SIZE") = remote::kCaptureInfoSize;
  m.attr("MAX_FAULT_TEXT") = remote::kMaxFaultText;

  py::class_<RemoteRobot, RobotInterface, std::shared_ptr<RemoteRobot>>(
      m, "RemoteRobot",
      "A robot in another process over the dlomimic robot protocol (docs/robots.md), a "
      "RobotInterface written in C++: run_plan's 1 kHz loop on it never takes the GIL. "
      "RemoteRobot(address, *, timeout_s=0.1, connect_timeout_s=10.0, trace_cycles=0) opens a "
      "session (HELLO). A reply later than timeout_s, one of another session or cycle, or a "
      "refusal ends the session for good: step() raises dlomimic.RobotError naming it (run_plan: "
      "robot_fault) and a HOLD is sent to the server.")
      .def(py::init([](const std::string& address, double timeout_s, double connect_timeout_s,
                       std::size_t trace_cycles) {
             py::gil_scoped_release release;
             return std::make_shared<RemoteRobot>(address, timeout_s, connect_timeout_s, trace_cycles);
           }),
           py::arg("address"), py::kw_only(), py::arg("timeout_s") = 0.1, py::arg("connect_timeout_s") = 10.0,
           py::arg("trace_cycles") = 0)
      .def("constraint_status", &RemoteRobot::constraint_status, py::call_guard<py::gil_scoped_release>(),
           "(constraint_1, constraint_2): the judge, asked of the server")
      .def("hold", &RemoteRobot::hold, py::call_guard<py::gil_scoped_release>(),
           "Tells the server to hold both arms at their measured poses and ends the session; True "
           "if the server acknowledged within timeout_s")
      .def("close", &RemoteRobot::hold, py::call_guard<py::gil_scoped_release>(), "same as hold()")
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](RemoteRobot& r, py::args) {
        py::gil_scoped_release release;
        r.hold();
        return false;
      })
      .def(
          "commanded_pose",
          [](const RemoteRobot& r, const std::string& arm) {
            return Vector7(r.commands().pose[static_cast<std::size_t>(arm_from_name(arm))]);
          },
          py::arg("arm"), "(7,) the pose command the next step() sends (the last one accepted)")
      .def(
          "commanded_gripper",
          [](const RemoteRobot& r, const std::string& arm) {
            return r.commands().gripper[static_cast<std::size_t>(arm_from_name(arm))];
          },
          py::arg("arm"), "the gripper command the next step() sends [N]")
      .def_property_readonly("session", &RemoteRobot::session, "the session id the server drew")
      .def_property_readonly("cycle", &RemoteRobot::cycle, "cycles completed in this session")
      .def_property_readonly("ended", &RemoteRobot::ended, "True once the session has ended")
      .def_property_readonly("end_reason", &RemoteRobot::end_reason, "why the session ended ('' while it runs)")
      .def_property_readonly("ended_at", &RemoteRobot::ended_at,
                             "time.monotonic() at which the session ended [s] (NaN while it runs)")
      .def_property_readonly("timeout_s", &RemoteRobot::timeout, "the bound on every reply [s]")
      .def_property_readonly("server_hold_timeout_s", &RemoteRobot::server_hold_timeout,
                             "the server's watchdog: it holds the arms after this long without a STEP [s]")
      .def_property_readonly("lockstep", &RemoteRobot::lockstep,
                             "True if the server's robot waits for every step (a simulator in lockstep)")
      .def_property_readonly("address", &RemoteRobot::address)
      .def(
          "trace",
          [](const RemoteRobot& r) {
            const auto n = static_cast<py::ssize_t>(r.traced());
            py::array_t<double> out({n, static_cast<py::ssize_t>(4)});
            auto v = out.mutable_unchecked<2>();
            for (py::ssize_t i = 0; i < n; ++i) {
              const auto& c = r.trace()[static_cast<std::size_t>(i)];
              v(i, 0) = c.call;
              v(i, 1) = c.sent;
              v(i, 2) = c.received;
              v(i, 3) = c.server_step;
            }
            return out;
          },
          "(n, 4) the traced cycles (trace_cycles): step() called, request sent, reply read "
          "(time.monotonic() [s]) and the server's own step time [s]");

  m.def(
      "serve_step",
      [](RobotInterface& robot, const py::bytes& payload) {
        const std::string_view in = payload;
        if (in.size() != remote::kCommandSize) {
          throw ParameterError("serve_step: a STEP payload has " + std::to_string(remote::kCommandSize) +
                               " bytes, got " + std::to_string(in.size()));
        }
        std::vector<std::uint8_t> out(remote::kMaxStateSize);
        std::size_t n = 0;
        {
          py::gil_scoped_release release;
          remote::Commands c;
          remote::unpack_commands(reinterpret_cast<const std::uint8_t*>(in.data()), c);
          const auto t0 = std::chrono::steady_clock::now();
          for (Arm arm : kArms) {
            const auto a = static_cast<std::size_t>(arm);
            robot.command_pose(arm, c.pose[a]);  // a rejected command keeps the previous one
            robot.command_gripper(arm, c.gripper[a]);
          }
          remote::StateReply r;
          r.status = robot.step();
          r.server_step_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          remote::read_robot(robot, r);
          n = remote::pack_state(r, out.data());
        }
        return py::bytes(reinterpret_cast<const char*>(out.data()), n);
      },
      py::arg("robot"), py::arg("payload"),
      "The server's cycle: applies a STEP's CommandBlock (bytes) to `robot` (a RobotInterface), "
      "steps it (GIL released) and returns the StateBlock of the reply (bytes)");
  m.def(
      "state_block",
      [](const RobotInterface& robot) {
        std::vector<std::uint8_t> out(remote::kMaxStateSize);
        remote::StateReply r;
        remote::read_robot(robot, r);
        return py::bytes(reinterpret_cast<const char*>(out.data()), remote::pack_state(r, out.data()));
      },
      py::arg("robot"), "The StateBlock (bytes) of `robot`'s current state, status Ok (the HELLO reply)");
}

}  // namespace dlomimic::bindings
