// Binds the execution layer into the core module (no MuJoCo): the primitive parameters, TaskPlan,
// TaskRunnerParams, CyclePacer and TaskRunner on any RobotInterface (C++ backend or Python
// subclass). TaskRunner.run releases the GIL; a Python robot's methods take it back per call.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/execution/cycle_pacer.hpp"
#include "dlomimic/execution/grip_check.hpp"
#include "dlomimic/execution/task_runner.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {

namespace {
template <class T>
void bind_copy(py::class_<T>& c) {
  c.def("__copy__", [](const T& self) { return T(self); })
      .def("__deepcopy__", [](const T& self, py::dict) { return T(self); }, py::arg("memo"));
}
}  // namespace

void bind_task_runner(py::module_& m) {
  py::enum_<RunReason> reason(m, "RunReason",
                              "Why TaskRunner.run returned or a session stopped (a pause: "
                              "need_grasp_target, block_full, cycles_done; an end: the others). "
                              "Members are named as recorded: RunReason.done.name == 'done'.");
  for (RunReason r : {RunReason::NeedGraspTarget, RunReason::BlockFull, RunReason::CyclesDone,
                      RunReason::Done, RunReason::Timeout, RunReason::SafetyStop,
                      RunReason::PhysicsError, RunReason::InvalidInput, RunReason::GraspFailed,
                      RunReason::SupportLost, RunReason::RobotFault, RunReason::MarkerNotFound,
                      RunReason::Interrupted}) {
    reason.value(to_string(r), r);
  }
  py::class_<GripCheck> grip_check(m, "GripCheck",
                                   "Grasp check by the gripper opening where the grasp point is NaN "
                                   "(not measured): holding = |opening - tube_diameter| <= "
                                   "opening_tolerance.");
  grip_check.def(py::init<>())
      .def_readwrite("tube_diameter", &GripCheck::tube_diameter, "outer diameter of the tube [m]")
      .def_readwrite("opening_tolerance", &GripCheck::opening_tolerance,
                     "admissible |gripper opening - tube_diameter| [m]")
      .def("holding", &GripCheck::holding, py::arg("gripper_opening"),
           "True if a closed gripper with this opening [m] holds the tube");
  bind_copy(grip_check);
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
                     "(false: one straight line, the inline layout's committed results)")
      .def_readwrite("settle_time", &GraspMotionParams::settle_time, "[s]")
      .def_readwrite("contact_force", &GraspMotionParams::contact_force,
                     "force-limited descent: close where the measured |f| first exceeds it [N] (0: off, "
                     "the paper's descent to the grasp pose)")
      .def_readwrite("motion", &GraspMotionParams::motion);
  py::class_<SupportParams>(m, "SupportParams", "The Support primitive.")
      .def(py::init<>())
      .def_readwrite("grip_force", &SupportParams::grip_force, "[N]")
      .def_readwrite("loss_time", &SupportParams::loss_time, "[s]")
      .def_readwrite("lift_first", &SupportParams::lift_first,
                     "a support motion that ends higher rises straight up first, then moves across "
                     "(false: one straight line, the inline layout's committed results)");
  py::class_<IdleParams>(m, "IdleParams", "The Idle primitive.")
      .def(py::init<>())
      .def_readwrite("release_time", &IdleParams::release_time, "[s]")
      .def_readwrite("retreat", &IdleParams::retreat, "[m]")
      .def_readwrite("transfer_clearance", &IdleParams::transfer_clearance, "[m]")
      .def_readwrite("motion", &IdleParams::motion);

  // One class per primitive kind (TaskStep.left/right is one of them); `kind` is its letter.
  const auto pose_or_none = [](const std::optional<Vector7>& pose) -> py::object {
    return pose ? py::cast(Vector7(*pose)) : py::none();
  };
  const auto optional_pose = [](const py::object& pose, const char* where, const char* name) {
    return pose.is_none() ? std::optional<Vector7>() : std::optional<Vector7>(vector_arg<7>(pose.cast<Array>(), where, name));
  };
  py::class_<GraspSpec>(m, "GraspSpec",
                        "G: look (vision), approach, close, verify the grasp, optionally carry the "
                        "tube as demonstrated.")
      .def(py::init([optional_pose](const Array& grasp_pose, double arc_length, const py::object& carry_to) {
             GraspSpec s;
             s.grasp_pose = vector_arg<7>(grasp_pose, "GraspSpec", "grasp_pose", " [x y z qw qx qy qz]");
             s.arc_length = arc_length;
             s.carry_to = optional_pose(carry_to, "GraspSpec", "carry_to");
             return s;
           }),
           py::arg("grasp_pose"), py::arg("arc_length"), py::arg("carry_to") = py::none(),
           "grasp_pose (7,): the demonstrated grasp pose at closing (base frame; its rotation is the "
           "reference of grasp_orientation); arc_length [m] of the marker to grasp; carry_to (7,) "
           "or None: the demonstrated pose at the end of the grasp state, the displacement "
           "grasp_pose -> carry_to repeated after the verified grasp")
      .def_property_readonly("kind", [](const GraspSpec&) { return std::string("G"); })
      .def_property_readonly("grasp_pose", copy_of(&GraspSpec::grasp_pose), "(7,) [x y z qw qx qy qz], base frame")
      .def_readonly("arc_length", &GraspSpec::arc_length, "[m]")
      .def_property_readonly("carry_to", [pose_or_none](const GraspSpec& s) { return pose_or_none(s.carry_to); },
                             "(7,) or None (no carry)")
      .def("__repr__", [](const GraspSpec& s) {
        return "GraspSpec(arc_length=" + std::to_string(s.arc_length) + (s.carry_to ? ", carry" : "") + ")";
      });
  py::class_<SupportSpec>(m, "SupportSpec",
                          "S: hold the tube while the other arm grasps, optionally after repeating "
                          "the demonstrated support motion.")
      .def(py::init([optional_pose](const py::object& motion_start, const py::object& motion_end) {
             if (motion_start.is_none() != motion_end.is_none()) {
               throw ParameterError(std::string("SupportSpec: motion_start and motion_end go together (the "
                                                "demonstrated support motion); got only ") +
                                    (motion_start.is_none() ? "motion_end" : "motion_start"));
             }
             SupportSpec s;
             if (!motion_start.is_none()) {
               s.motion = DemonstratedMotion{*optional_pose(motion_start, "SupportSpec", "motion_start"),
                                             *optional_pose(motion_end, "SupportSpec", "motion_end")};
             }
             return s;
           }),
           py::arg("motion_start") = py::none(), py::arg("motion_end") = py::none(),
           "motion_start, motion_end (7,) or None: the demonstrated poses at the start and the end "
           "of the support state, whose displacement the arm repeats first; None: hold the pose")
      .def_property_readonly("kind", [](const SupportSpec&) { return std::string("S"); })
      .def_property_readonly(
          "motion_start", [](const SupportSpec& s) -> py::object { return s.motion ? py::cast(Vector7(s.motion->start)) : py::none(); },
          "(7,) or None (holds)")
      .def_property_readonly(
          "motion_end", [](const SupportSpec& s) -> py::object { return s.motion ? py::cast(Vector7(s.motion->end)) : py::none(); },
          "(7,) or None (holds)")
      .def("__repr__", [](const SupportSpec& s) { return std::string(s.motion ? "SupportSpec(moving)" : "SupportSpec()"); });
  py::class_<ManipulateSpec>(m, "ManipulateSpec", "M: the haptic primitive tracking reference chunk P_i.")
      .def(py::init([](int chunk) { return ManipulateSpec{chunk}; }), py::arg("chunk"),
           "chunk: index of the reference chunk in the TaskPlan (TaskPlan.add_chunk's return)")
      .def_property_readonly("kind", [](const ManipulateSpec&) { return std::string("M"); })
      .def_readonly("chunk", &ManipulateSpec::chunk)
      .def("__repr__", [](const ManipulateSpec& s) { return "ManipulateSpec(chunk=" + std::to_string(s.chunk) + ")"; });
  py::class_<IdleSpec>(m, "IdleSpec", "I: release, back off and move to the rest pose.")
      .def(py::init([](const Array& rest) {
             IdleSpec s;
             s.rest = vector_arg<7>(rest, "IdleSpec", "rest", " [x y z qw qx qy qz]");
             return s;
           }),
           py::arg("rest"), "rest (7,): the rest pose (base frame)")
      .def_property_readonly("kind", [](const IdleSpec&) { return std::string("I"); })
      .def_property_readonly("rest", copy_of(&IdleSpec::rest), "(7,) [x y z qw qx qy qz], base frame")
      .def("__repr__", [](const IdleSpec&) { return std::string("IdleSpec()"); });
  py::class_<TaskStep>(m, "TaskStep", "One combined state with its demonstration time span.")
      .def_readonly("start", &TaskStep::start, "[s]")
      .def_readonly("end", &TaskStep::end, "[s]")
      .def_readonly("left", &TaskStep::left, "GraspSpec | SupportSpec | ManipulateSpec | IdleSpec")
      .def_readonly("right", &TaskStep::right, "GraspSpec | SupportSpec | ManipulateSpec | IdleSpec");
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
          py::arg("start"), py::arg("end"), py::arg("left"), py::arg("right"),
          "Appends a combined state [start, end] s of the demonstration; left, right: a GraspSpec, "
          "SupportSpec, ManipulateSpec or IdleSpec each.")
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

  py::class_<InternalForceBand> band(
      m, "InternalForceBand",
      "TaskRunnerParams.internal_force_band: while both hands hold the tube, the Support yields along "
      "the line between them so that f_int stays in [lower, upper] (d' = gain (f_int - clamp(f_int, "
      "lower, upper)), |d'| <= max_speed, |d| <= max_offset; docs/execution.md).");
  band.def(py::init<>())
      .def_readwrite("enabled", &InternalForceBand::enabled, "regulate (False: the paper's Support)")
      .def_readwrite("lower", &InternalForceBand::lower, "f_lo [N] (negative: compression)")
      .def_readwrite("upper", &InternalForceBand::upper, "f_hi [N] (positive: tension)")
      .def_readwrite("gain", &InternalForceBand::gain, "compliance along the line [m/(N s)]")
      .def_readwrite("max_offset", &InternalForceBand::max_offset, "bound on |d| [m]")
      .def_readwrite("max_speed", &InternalForceBand::max_speed, "bound on |d'| [m/s]")
      .def(
          "validate", [](const InternalForceBand& b) { b.validate("InternalForceBand"); },
          "ParameterError naming the field unless lower <= upper and gain, max_offset, max_speed > 0");
  bind_copy(band);

  py::class_<TaskRunnerParams> runner_params(m, "TaskRunnerParams", "Parameters of the task runner.");
  bind_copy(runner_params);
  runner_params.def(py::init<>())
      .def_readwrite("admittance", &TaskRunnerParams::admittance)
      .def_readwrite("time_warp", &TaskRunnerParams::time_warp,
                     "TimeWarp: Manipulate's eq. (4) (default: the paper's delta_tau 1.2, "
                     "delta_tau_min 0.2 [samples/cycle], p_tau 10 [samples/(cycle m)]); each haptic "
                     "primitive runs a copy from tau = 0")
      .def_readwrite("manipulate_grip_force", &TaskRunnerParams::manipulate_grip_force, "[N]")
      .def_readwrite("grasp", &TaskRunnerParams::grasp)
      .def_readwrite("support", &TaskRunnerParams::support)
      .def_readwrite("idle", &TaskRunnerParams::idle)
      .def_readwrite("timeout", &TaskRunnerParams::timeout, "[s]")
      .def_readwrite("block_capacity", &TaskRunnerParams::block_capacity, "cycles per block")
      .def_property("look_offset", copy_of(&TaskRunnerParams::look_offset), assign_to(&TaskRunnerParams::look_offset),
                     "(3,) hand offset before a look (base frame, y mirrored for the right arm) [m]")
      .def_readwrite("replay", &TaskRunnerParams::replay,
                     "baseline: Manipulate = position replay of the reference (no admittance)")
      .def_readwrite("grip_check", &TaskRunnerParams::grip_check,
                     "GripCheck: Grasp verification and Support loss by the gripper opening where "
                     "the robot reports grasp_point = NaN")
      .def_property(
          "base_pose", [](const TaskRunnerParams& p) { return p.base_pose; },
          [](TaskRunnerParams& p, const Array& pose) {
            p.base_pose = vector_arg<7>(pose, "TaskRunnerParams", "base_pose");
          },
          "(7,) the recorded base pose in the world [x y z qw qx qy qz] (the base does not move)")
      .def_readwrite("absolute_carry", &TaskRunnerParams::absolute_carry,
                     "Grasp carry / Support motion: False = the demonstrated displacement from where "
                     "the arm is (default), True = to the demonstrated end position (base frame)")
      .def_readwrite("absolute_carry_height", &TaskRunnerParams::absolute_carry_height,
                     "with absolute_carry False: the carry's x, y relative, its end height the "
                     "demonstrated one (base z)")
      .def_readwrite("grasp_retries", &TaskRunnerParams::grasp_retries,
                     "re-grasp retries per grasp after a failed verification (0: the paper's one try)")
      .def_readwrite("retry_backoff", &TaskRunnerParams::retry_backoff,
                     "lift of a retry's back-off above the failed grasp pose [m]")
      .def_readwrite("internal_force_band", &TaskRunnerParams::internal_force_band,
                     "InternalForceBand: the Support's internal-force regulation (enabled False: off, "
                     "the paper's position-controlled Support)")
      .def_readwrite("register_references", &TaskRunnerParams::register_references,
                     "reference registration: every Manipulate reference position moves by the x, y of "
                     "the plan's first grasp's offset, vision-based - demonstrated grasp position "
                     "(False: the paper's references as demonstrated)")
      .def_readwrite("settle", &TaskRunnerParams::settle,
                     "SettleParams: every Manipulate's settle phase after its reference (enabled "
                     "False: the paper's primitive)")
      .def("validate", &TaskRunnerParams::validate);


  py::class_<CycleTiming>(m, "CycleTiming", "Timing statistics of a paced loop.")
      .def_readonly("cycles", &CycleTiming::cycles, "paced cycles")
      .def_readonly("overruns", &CycleTiming::overruns, "cycles whose work ended after the deadline")
      .def_readonly("max_cycle", &CycleTiming::max_cycle, "longest cycle (work) time [s]")
      .def_readonly("p99_cycle", &CycleTiming::p99_cycle, "99th percentile of the cycle times [s]")
      .def_readonly("max_overrun", &CycleTiming::max_overrun, "longest overrun past a deadline [s]")
      .def_readonly("last_overrun", &CycleTiming::last_overrun, "overrun of the last cycle [s]");
  py::class_<PacerClock>(m, "PacerClock",
                         "The time source of a CyclePacer (monotonic, in integer nanoseconds); "
                         "ManualPacerClock is the one to construct from Python (the wall clock "
                         "is the default).");
  py::class_<ManualPacerClock, PacerClock>(m, "ManualPacerClock",
                                           "A fake clock for deterministic pacing: its time moves only "
                                           "by advance() (a cycle's work) or by the pacer's sleep, "
                                           "which jumps it to the deadline.")
      .def(py::init<double>(), py::arg("start") = 0.0, "start [s]: finite and >= 0")
      .def("advance", &ManualPacerClock::advance, py::arg("seconds"),
           "moves the time forward by seconds >= 0 (rounded to 1 ns)")
      .def_property_readonly("now", &ManualPacerClock::now, "the time [s]")
      .def_property_readonly("now_ns", &ManualPacerClock::now_ns, "the time [ns]")
      .def_property_readonly("sleeps", &ManualPacerClock::sleeps, "sleeps of a pacer on it so far");
  py::class_<CyclePacer>(m, "CyclePacer",
                         "Real-time pacing to a clock (the wall clock unless `clock` is given): each "
                         "cycle's work, then a sleep until its deadline one period later; overruns "
                         "are not caught up.")
      .def(py::init([](double period, double max_overrun, PacerClock* clock) {
             return clock == nullptr ? std::make_unique<CyclePacer>(period, max_overrun)
                                     : std::make_unique<CyclePacer>(period, max_overrun, *clock);
           }),
           py::arg("period"), py::arg("max_overrun"), py::arg("clock") = nullptr, py::keep_alive<1, 4>(),
           "period [s] > 0, max_overrun [s] >= 0 (an overrun beyond it fails the cycle); clock: a "
           "PacerClock (ManualPacerClock in tests), None for the wall clock")
      .def("start", &CyclePacer::start, "(re)starts the clock: the current cycle begins now")
      .def("finish_cycle", &CyclePacer::finish_cycle, py::call_guard<py::gil_scoped_release>(),
           "ends the current cycle's work and sleeps until its deadline; False if the overrun "
           "exceeded max_overrun")
      .def("timing", &CyclePacer::timing, "CycleTiming so far")
      .def_property_readonly("period", &CyclePacer::period, "[s]")
      .def_property_readonly("max_overrun", &CyclePacer::max_overrun, "[s]");

  py::class_<TaskRunner>(m, "TaskRunner",
                         "Autonomous execution of a TaskPlan on a RobotInterface (C++ backend or "
                         "Python subclass): run(max_cycles) loops at the robot's rate in C++ with "
                         "the GIL released; the robot is kept alive by the runner.")
      .def(py::init([](RobotInterface& robot, const TaskPlan& plan, const TaskRunnerParams& params) {
             return std::make_unique<TaskRunner>(robot, plan, params);
           }),
           py::arg("robot"), py::arg("plan"), py::arg("params") = TaskRunnerParams(), py::keep_alive<1, 2>())
      .def(
          "run",
          [](TaskRunner& self, std::int64_t max_cycles, CyclePacer* pacer) {
            RunReason r;
            {
              py::gil_scoped_release release;
              r = self.run(max_cycles, pacer);
            }
            // Ctrl-C during a C++ loop is seen here, once the loop has returned.
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            return r;
          },
          py::arg("max_cycles"), py::arg("pacer") = nullptr,
          "Runs up to max_cycles control cycles (paced by `pacer`, a CyclePacer, if given); returns "
          "why it stopped, a RunReason: need_grasp_target, block_full, cycles_done, done, timeout, "
          "safety_stop, physics_error, invalid_input, grasp_failed, support_lost, robot_fault (a "
          "non-finite state or a deadline overrun beyond the pacer's bound; message names it). An exception of the robot propagates (dlomimic.RobotError for a "
          "Python robot, naming the call) and stops the runner.")
      .def(
          "set_grasp_target",
          [](TaskRunner& self, const std::string& arm, const Array& pose) {
            const Vector7 p = vector_arg<7>(pose, "TaskRunner.set_grasp_target", "pose");
            if (self.set_grasp_target(arm_from_name(arm), p) != Status::Ok) {
              throw ParameterError("TaskRunner.set_grasp_target: no grasp of the " + arm +
                                   " arm is pending, or the pose is not finite with a unit "
                                   "quaternion");
            }
          },
          py::arg("arm"), py::arg("pose"), "Grasp pose (7,) (base frame) of the pending Grasp.")
      .def_property_readonly("pending_grasp_arm",
                             [](const TaskRunner& self) { return std::string(to_string(self.pending_grasp_arm())); })
      .def_property_readonly(
          "pending_grasp",
          [](const TaskRunner& self) -> py::object {
            const GraspSpec* spec = self.pending_grasp();
            return spec != nullptr ? py::cast(GraspSpec(*spec)) : py::none();
          },
          "GraspSpec of the pending Grasp (a copy); None if no grasp is pending")
      .def_property_readonly("current_step", &TaskRunner::current_step, "index into plan.steps")
      .def_property_readonly("grasp_attempt", &TaskRunner::grasp_attempt,
                             "re-grasp retries used by the current state's grasp (0: its first try)")
      .def_property_readonly("last_grasp_failure",
                             [](const TaskRunner& self) { return std::string(self.last_grasp_failure()); },
                             "why the last retried grasp failed ('' if none did)")
      .def_property_readonly("cycles", &TaskRunner::cycles, "control cycles run")
      .def_property_readonly("start_time", &TaskRunner::start_time, "robot time at the first cycle [s]")
      .def_property_readonly("last_time", &TaskRunner::last_time,
                             "robot time of the last recorded cycle [s] (start_time before any)")
      .def_property_readonly("elapsed", &TaskRunner::elapsed, "robot time since the first cycle [s] "
                             "(asks the robot)")
      .def_property_readonly("message", &TaskRunner::message)
      .def_property_readonly("peak_force", &TaskRunner::peak_force, "(left, right) peak |f| during Manipulate [N]")
      .def_property_readonly(
          "peak_force_by_kind",
          [](const TaskRunner& self) {
            py::dict out;
            for (Arm arm : kArms) {
              py::dict kinds;
              for (Primitive kind : {Primitive::Grasp, Primitive::Support, Primitive::Manipulate, Primitive::Idle}) {
                const double f = self.force_stats().peak(arm, kind);
                kinds[py::str(std::string(1, to_letter(kind)))] = std::isnan(f) ? py::object(py::none()) : py::cast(f);
              }
              out[to_string(arm)] = kinds;
            }
            return out;
          },
          "{'left': {'G': .., 'S': .., 'M': .., 'I': ..}, 'right': {..}}: peak |f| [N] of the recorded "
          "cycles per arm and primitive kind (None: the arm never ran that kind)")
      .def_property_readonly(
          "internal_force_peak",
          [](const TaskRunner& self) -> py::object {
            const ForceStats& stats = self.force_stats();
            if (stats.internal_peak_step() < 0) return py::none();
            py::dict out;
            out["force"] = stats.internal_peak();
            out["time"] = stats.internal_peak_time();
            out["step"] = stats.internal_peak_step();
            return out;
          },
          "{'force': f_int [N] (signed: + pulls the tube apart, - pushes it together), 'time': robot "
          "time [s], 'step': combined state} at the largest |f_int| while both hands held the tube; "
          "None if they never did (docs/execution.md)")
      .def_property_readonly(
          "safety_stop",
          [](const TaskRunner& self) -> py::object {
            const SafetyStopSite& site = self.safety_stop();
            if (site.step < 0) return py::none();
            py::dict out;
            out["step"] = site.step;
            out["arm"] = to_string(site.arm);
            out["force"] = site.force;
            out["time"] = site.time;
            return out;
          },
          "{'step', 'arm', 'force' [N], 'time' [s]} of the safety stop (the arm with the larger |f| in "
          "the stopping cycle); None if the run did not end in one")
      .def_property_readonly(
          "internal_force_offset_peak",
          [](const TaskRunner& self) -> py::object {
            if (!self.params().internal_force_band.enabled) return py::none();
            return py::cast(self.internal_force_regulator().peak_offset());
          },
          "largest |d| of the Support's internal-force regulation [m]; None when it is off")
      .def_property_readonly(
          "reference_offset", [](const TaskRunner& self) -> Vector3 { return self.reference_offset(); },
          "(3,) the reference registration's offset [m], base frame, z = 0 (zeros with "
          "register_references off or before the first grasp)")
      .def(
          "grasp_offset",
          [](const TaskRunner& self, const std::string& arm) -> Vector3 {
            return self.grasp_offset(arm_from_name(arm));
          },
          py::arg("arm"),
          "(3,) vision-based - demonstrated grasp position of the arm's last grasp [m] (zeros before it)")
      .def_property_readonly("step_start_times", &TaskRunner::step_start_times,
                             "robot time each step started [s] (NaN: not reached)")
      .def_property_readonly("block_size", &TaskRunner::block_size)
      .def(
          "block",
          [](const TaskRunner& self) { return block_dict(self.recording()); },
          "The recorded cycles since the last clear_block(): dict stream name -> (n, k) / (n,) "
          "array (the demonstration schema's streams plus 'step').")
      .def("clear_block", &TaskRunner::clear_block)
      .def_property_readonly("n_haptic", &TaskRunner::n_haptic)
      .def(
          "haptic_log",
          [](const TaskRunner& self, int chunk) {
            if (chunk < 0 || chunk >= self.n_haptic()) {
              throw ParameterError("TaskRunner.haptic_log: chunk " + std::to_string(chunk) +
                                   " out of range [0, " + std::to_string(self.n_haptic()) + ")");
            }
            return haptic_log_dict(self.haptic(chunk));
          },
          py::arg("chunk"),
          "The log of the haptic primitive of chunk i: time (n,) since its reset [s], tau (n,) "
          "[samples], e (n, 3) [m], e_norm (n,) [m], m, d, k (n,) along e [kg, Ns/m, N/m].")
      .def(
          "haptic_reference_offset",
          [](const TaskRunner& self, int chunk) -> Vector3 {
            if (chunk < 0 || chunk >= self.n_haptic()) {
              throw ParameterError("TaskRunner.haptic_reference_offset: chunk " + std::to_string(chunk) +
                                   " out of range [0, " + std::to_string(self.n_haptic()) + ")");
            }
            return self.haptic(chunk).reference_offset();
          },
          py::arg("chunk"),
          "(3,) what the reference registration moved chunk i's reference by when it started [m] "
          "(zeros: off, or not started)");
}

}  // namespace dlomimic::bindings
