// Binds the execution layer: primitive parameters, TaskPlan, TaskRunnerParams and SimExecution
// (the TaskRunner on a SimRobot) into dlomimic._core.sim.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/execution/task_runner.hpp"
#include "dlomimic/sim/sim_execution.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

using sim::SimExecution;
using sim::Simulator;

void bind_task_runner(py::module_& m) {
  py::class_<MinJerkParams>(m, "MinJerkParams", "Speeds of a minimum-jerk point-to-point motion.")
      .def(py::init<>())
      .def_readwrite("speed", &MinJerkParams::speed, "mean translational speed [m/s]")
      .def_readwrite("angular_speed", &MinJerkParams::angular_speed, "mean rotational speed [rad/s]")
      .def_readwrite("min_duration", &MinJerkParams::min_duration, "shortest motion [s]");
  py::class_<GraspMotionParams>(m, "GraspMotionParams", "The motion of the Grasp primitive.")
      .def(py::init<>())
      .def_readwrite("approach", &GraspMotionParams::approach, "pre-grasp distance [m]")
      .def_readwrite("grip_force", &GraspMotionParams::grip_force, "[N]")
      .def_readwrite("close_time", &GraspMotionParams::close_time, "[s]")
      .def_readwrite("verify_time", &GraspMotionParams::verify_time, "[s]")
      .def_readwrite("tolerance", &GraspMotionParams::tolerance, "grasp point tolerance [m]")
      .def_readwrite("lift", &GraspMotionParams::lift, "lift after the grasp [m]")
      .def_readwrite("lift_first", &GraspMotionParams::lift_first,
                     "a carry that ends higher rises straight up first, then moves across "
                     "(false: one straight line, as before issue 14)")
      .def_readwrite("settle_time", &GraspMotionParams::settle_time, "[s]")
      .def_readwrite("motion", &GraspMotionParams::motion);
  py::class_<SupportParams>(m, "SupportParams", "The Support primitive.")
      .def(py::init<>())
      .def_readwrite("grip_force", &SupportParams::grip_force, "[N]")
      .def_readwrite("loss_time", &SupportParams::loss_time, "[s]")
      .def_readwrite("lift_first", &SupportParams::lift_first,
                     "a support motion that ends higher rises straight up first, then moves across "
                     "(false: one straight line, as before issue 14)");
  py::class_<IdleParams>(m, "IdleParams", "The Idle primitive.")
      .def(py::init<>())
      .def_readwrite("release_time", &IdleParams::release_time, "[s]")
      .def_readwrite("retreat", &IdleParams::retreat, "[m]")
      .def_readwrite("transfer_clearance", &IdleParams::transfer_clearance, "[m]")
      .def_readwrite("motion", &IdleParams::motion);

  py::class_<PrimitiveSpec>(m, "PrimitiveSpec", "One arm's primitive within a combined state.")
      .def(py::init([](const std::string& kind, const Array& setpoint, double arc_length, int chunk,
                       double lift, py::object carry_to) {
             PrimitiveSpec s;
             s.kind = primitive_from_letter(kind);
             s.setpoint = vector_arg<7>(setpoint, "PrimitiveSpec", "setpoint");
             s.arc_length = arc_length;
             s.chunk = chunk;
             s.lift = lift;
             if (!carry_to.is_none()) {
               s.carry_to = vector_arg<7>(carry_to.cast<Array>(), "PrimitiveSpec", "carry_to");
               s.carry = true;
             }
             return s;
           }),
           py::arg("kind"), py::arg("setpoint") = Eigen::VectorXd((Eigen::VectorXd(7) << 0, 0, 0, 1, 0, 0, 0).finished()),
           py::arg("arc_length") = 0.0, py::arg("chunk") = -1, py::arg("lift") = 0.0,
           py::arg("carry_to") = py::none(),
           "kind 'G'|'S'|'M'|'I'; setpoint (7,) (I: rest pose, G: reference grasp pose), "
           "arc_length [m] (G), chunk index (M), lift [m] (G), carry_to (7,) (G: demonstrated pose "
           "at the end of the grasp state, repeated relative to the grasp)")
      .def_property_readonly("kind", [](const PrimitiveSpec& s) { return std::string(1, to_letter(s.kind)); })
      .def_readonly("setpoint", &PrimitiveSpec::setpoint)
      .def_readonly("arc_length", &PrimitiveSpec::arc_length)
      .def_readonly("chunk", &PrimitiveSpec::chunk)
      .def_readonly("lift", &PrimitiveSpec::lift)
      .def_readonly("carry_to", &PrimitiveSpec::carry_to)
      .def_readonly("carry", &PrimitiveSpec::carry)
      .def("__repr__", [](const PrimitiveSpec& s) {
        return std::string("PrimitiveSpec('") + to_letter(s.kind) + "')";
      });
  py::class_<TaskStep>(m, "TaskStep", "One combined state with its demonstration time span.")
      .def_readonly("start", &TaskStep::start, "[s]")
      .def_readonly("end", &TaskStep::end, "[s]")
      .def_readonly("left", &TaskStep::left)
      .def_readonly("right", &TaskStep::right);
  py::class_<TaskPlan>(m, "TaskPlan", "Combined states to execute and the reference chunks P_i.")
      .def(py::init<>())
      .def(
          "add_chunk",
          [](TaskPlan& p, const Trajectory& t) {
            p.chunks.push_back(t);
            return static_cast<int>(p.chunks.size()) - 1;
          },
          py::arg("trajectory"), "Appends a reference chunk; returns its index.")
      .def(
          "add_step",
          [](TaskPlan& p, double start, double end, const PrimitiveSpec& left,
             const PrimitiveSpec& right) { p.steps.push_back(TaskStep{start, end, left, right}); },
          py::arg("start"), py::arg("end"), py::arg("left"), py::arg("right"))
      .def("validate", &TaskPlan::validate, "ParameterError naming the step if the plan is invalid.")
      .def_readonly("steps", &TaskPlan::steps)
      .def_property_readonly("n_chunks", [](const TaskPlan& p) { return p.chunks.size(); })
      .def("chunk", [](const TaskPlan& p, int i) {
        if (i < 0 || static_cast<std::size_t>(i) >= p.chunks.size()) {
          throw ParameterError("TaskPlan.chunk: index " + std::to_string(i) + " out of range [0, " +
                               std::to_string(p.chunks.size()) + ")");
        }
        return p.chunks[static_cast<std::size_t>(i)];
      });

  py::class_<TaskRunnerParams>(m, "TaskRunnerParams", "Parameters of the task runner.")
      .def(py::init<>())
      .def_readwrite("admittance", &TaskRunnerParams::admittance)
      .def_readwrite("delta_tau", &TaskRunnerParams::delta_tau, "eq. (4) [samples/cycle]")
      .def_readwrite("delta_tau_min", &TaskRunnerParams::delta_tau_min, "eq. (4) [samples/cycle]")
      .def_readwrite("p_tau", &TaskRunnerParams::p_tau, "eq. (4) [1/m]")
      .def_readwrite("manipulate_grip_force", &TaskRunnerParams::manipulate_grip_force, "[N]")
      .def_readwrite("grasp", &TaskRunnerParams::grasp)
      .def_readwrite("support", &TaskRunnerParams::support)
      .def_readwrite("idle", &TaskRunnerParams::idle)
      .def_readwrite("timeout", &TaskRunnerParams::timeout, "[s]")
      .def_readwrite("block_capacity", &TaskRunnerParams::block_capacity, "cycles per block")
      .def_readwrite("look_offset", &TaskRunnerParams::look_offset,
                     "(3,) hand offset before a look (base frame, y mirrored for the right arm) [m]")
      .def_readwrite("replay", &TaskRunnerParams::replay,
                     "baseline: Manipulate = position replay of the reference (no admittance)")
      .def_readwrite("absolute_carry", &TaskRunnerParams::absolute_carry,
                     "Grasp carry / Support motion: False = the demonstrated displacement from where "
                     "the arm is (default), True = to the demonstrated end position (base frame)")
      .def("validate", &TaskRunnerParams::validate);

  py::class_<SimExecution>(m, "SimExecution",
                           "A TaskRunner on a SimRobot over a Simulator: run(max_cycles) loops "
                           "at 1 kHz in C++ with the GIL released.")
      .def(py::init([](Simulator& simulator, const TaskPlan& plan, const TaskRunnerParams& params,
                       double testbed_noise, std::uint64_t seed) {
             sim::SimRobotParams robot;
             robot.testbed_noise = testbed_noise;
             robot.seed = seed;
             return std::make_unique<SimExecution>(simulator, plan, params, robot);
           }),
           py::arg("simulator"), py::arg("plan"), py::arg("params") = TaskRunnerParams(),
           py::arg("testbed_noise") = 0.005, py::arg("seed") = 0, py::keep_alive<1, 2>())
      .def(
          "run",
          [](SimExecution& self, std::int64_t max_cycles) {
            RunReason r;
            {
              py::gil_scoped_release release;
              r = self.runner().run(max_cycles);
            }
            return std::string(to_string(r));
          },
          py::arg("max_cycles"),
          "Runs up to max_cycles control cycles; returns why it stopped: 'need_grasp_target', "
          "'block_full', 'cycles_done', 'done', 'timeout', 'safety_stop', 'physics_error', "
          "'invalid_input', 'grasp_failed', 'support_lost'.")
      .def(
          "set_grasp_target",
          [](SimExecution& self, const std::string& arm, const Array& pose) {
            const Vector7 p = vector_arg<7>(pose, "SimExecution.set_grasp_target", "pose");
            if (self.runner().set_grasp_target(arm_from_name(arm), p) != Status::Ok) {
              throw ParameterError("SimExecution.set_grasp_target: no grasp of the " + arm +
                                   " arm is pending, or the pose is not finite with a unit "
                                   "quaternion");
            }
          },
          py::arg("arm"), py::arg("pose"), "Grasp pose (7,) (base frame) of the pending Grasp.")
      .def_property_readonly("pending_grasp_arm", [](SimExecution& self) {
        return std::string(to_string(self.runner().pending_grasp_arm()));
      })
      .def_property_readonly("pending_grasp", [](SimExecution& self) { return self.runner().pending_grasp(); })
      .def_property_readonly("current_step", [](SimExecution& self) { return self.runner().current_step(); })
      .def_property_readonly("cycles", [](SimExecution& self) { return self.runner().cycles(); })
      .def_property_readonly("elapsed", [](SimExecution& self) { return self.runner().elapsed(); },
                             "robot time since the first cycle [s]")
      .def_property_readonly("message", [](SimExecution& self) { return self.runner().message(); })
      .def_property_readonly("peak_force", [](SimExecution& self) { return self.runner().peak_force(); },
                             "(left, right) peak |f| during Manipulate [N]")
      .def_property_readonly("step_start_times",
                             [](SimExecution& self) { return self.runner().step_start_times(); })
      .def_property_readonly("block_size", [](SimExecution& self) { return self.runner().block_size(); })
      .def(
          "block",
          [](SimExecution& self) {
            py::dict out;
            const auto& names = TaskRunner::stream_names();
            const Eigen::Index n = self.runner().block_size();
            for (std::size_t i = 0; i < names.size(); ++i) {
              const auto& b = self.runner().block(static_cast<int>(i));
              if (b.cols() == 1) {
                out[py::str(names[i])] = Eigen::VectorXd(b.col(0).head(n));
              } else {
                out[py::str(names[i])] = Eigen::MatrixXd(b.topRows(n));
              }
            }
            return out;
          },
          "The recorded cycles since the last clear_block(): dict stream name -> (n, k) / (n,) "
          "array (the demonstration schema's streams plus 'step').")
      .def("clear_block", [](SimExecution& self) { self.runner().clear_block(); })
      .def(
          "haptic_log",
          [](SimExecution& self, int chunk) {
            if (chunk < 0 || chunk >= self.runner().n_haptic()) {
              throw ParameterError("SimExecution.haptic_log: chunk " + std::to_string(chunk) +
                                   " out of range [0, " + std::to_string(self.runner().n_haptic()) + ")");
            }
            return haptic_log_dict(self.runner().haptic(chunk));
          },
          py::arg("chunk"),
          "The log of the haptic primitive of chunk i: time (n,) since its reset [s], tau (n,) "
          "[samples], e (n, 3) [m], e_norm (n,) [m], m, d, k (n,) along e [kg, Ns/m, N/m].")
      .def(
          "arm_state",
          [](SimExecution& self, const std::string& arm) {
            const ArmState& s = self.robot().state(arm_from_name(arm));
            py::dict out;
            out["pose"] = s.pose;
            out["wrench"] = s.wrench;
            out["gripper_opening"] = s.gripper_opening;
            out["gripper_command"] = s.gripper_command;
            out["grasp_point"] = s.grasp_point;
            return out;
          },
          py::arg("arm"), "The sensed state of an arm (pose (7,), wrench (6,), gripper, grasp point).")
      .def(
          "robot_profile",
          [](SimExecution& self) {
            const auto& p = self.robot().profile();
            py::dict out;
            out["cycles"] = p.cycles;
            out["control_s"] = p.control_s;
            out["physics_s"] = p.physics_s;
            out["sense_s"] = p.sense_s;
            return out;
          },
          "Where the SimRobot's cycles went: cycles, control_s (Cartesian control: FK, IK), "
          "physics_s (Simulator.step), sense_s (sensing, safety check) [s]")
      .def("testbed_pose_estimate", [](SimExecution& self) { return self.robot().testbed_pose_estimate(); },
           "(7,) the robot's noisy estimate of the testbed pose, base frame");
}

}  // namespace dlomimic::bindings
