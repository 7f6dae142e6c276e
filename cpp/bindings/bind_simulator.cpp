#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <sstream>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/scene_facts.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

using sim::Frame;
using sim::Simulator;

Frame frame_from_name(const std::string& name) {
  if (name == "world") return Frame::World;
  if (name == "base") return Frame::Base;
  throw ParameterError("unknown frame '" + name + "'; valid frames are 'world', 'base'");
}

}  // namespace

void bind_simulator(py::module_& m) {
  m.def("enable_stage_timers", &sim::enable_stage_timers, py::arg("on"),
        "Turns MuJoCo's stage timers (mjData.timer, Simulator.stage_timers()) on or off for every "
        "model of the process (the global mjcb_time callback).");
  m.attr("STATE_LOG_RATE_HZ") = sim::StateLog::kDefaultRateHz;  // [Hz], state_log.hpp
  py::class_<sim::SimState>(m, "SimState", "A full snapshot of a Simulator (Simulator.save()).")
      .def_readonly("time", &sim::SimState::time, "simulated time [s]");

  py::class_<sim::ConstraintFacts>(m, "ConstraintFacts", "One wall-pair constraint as built.")
      .def_readonly("name", &sim::ConstraintFacts::name)
      .def_readonly("wall_length", &sim::ConstraintFacts::wall_length, "[m]")
      .def_readonly("wall_height", &sim::ConstraintFacts::wall_height, "[m]")
      .def_readonly("wall_gap", &sim::ConstraintFacts::wall_gap, "clear gap [m]")
      .def_readonly("pose_world", &sim::ConstraintFacts::pose_world, "(7,) in the world")
      .def_readonly("pose_base", &sim::ConstraintFacts::pose_base, "(7,) in the base frame");

  py::class_<sim::SceneFacts>(m, "SceneFacts", "Facts read back from the compiled model.")
      .def_readonly("timestep", &sim::SceneFacts::timestep, "[s]")
      .def_readonly("tube_length", &sim::SceneFacts::tube_length, "[m]")
      .def_readonly("tube_radius", &sim::SceneFacts::tube_radius, "[m]")
      .def_readonly("tube_mass", &sim::SceneFacts::tube_mass, "[kg]")
      .def_readonly("tube_segments", &sim::SceneFacts::tube_segments)
      .def_readonly("tube_bending_stiffness", &sim::SceneFacts::tube_bending_stiffness, "EI [N m^2]")
      .def_readonly("tube_joint_damping", &sim::SceneFacts::tube_joint_damping, "[N m s/rad]")
      .def_readonly("constraints", &sim::SceneFacts::constraints)
      .def_readonly("arm_dof", &sim::SceneFacts::arm_dof, "(left, right)")
      .def_readonly("camera", &sim::SceneFacts::camera, "head camera intrinsics")
      .def_readonly("marker_arc_lengths", &sim::SceneFacts::marker_arc_lengths, "[m]");

  py::class_<Simulator>(m, "Simulator",
                        "The MuJoCo simulation of the tube-mounting scene. Per-arm values are in the "
                        "robot base frame; arms are named 'left' / 'right'.")
      .def(py::init<const sim::SceneParams&>(), py::arg("params") = sim::SceneParams())
      .def_static(
          "from_mjcf",
          [](const std::string& xml, const sim::SceneParams& params) {
            return std::make_unique<Simulator>(xml, params);
          },
          py::arg("mjcf"), py::arg("params") = sim::SceneParams(),
          "From MJCF text; arms/tube/testbed are looked up by name if present.")
      .def_static("from_mjcf_path", &Simulator::from_mjcf_path, py::arg("path"),
                  py::arg("params") = sim::SceneParams(),
                  "From an MJCF file: <include>, meshes and textures resolved relative to it. The "
                  "model must have every name of required_names(params) (docs/scene_names.md); one "
                  "ParameterError lists every missing name. params: the numbers the file cannot "
                  "give (marker colours, tube segments, walls).")
      .def_static("required_names", &Simulator::required_names, py::arg("params") = sim::SceneParams(),
                  "The names ('type:name') a full scene of params must have.")
      .def_property_readonly("time", &Simulator::time, "simulated time [s]")
      .def_property_readonly("timestep", &Simulator::timestep, "[s]")
      .def_property_readonly("params", &Simulator::params)
      .def_property_readonly("mjcf", &Simulator::mjcf, "the MJCF text that was loaded")
      .def_property_readonly("fault", &Simulator::fault, "why the last step failed ('' if it did not)")
      .def(
          "step",
          [](Simulator& s, int n) {
            if (n < 0) throw ParameterError("step: n must be >= 0, got " + std::to_string(n));
            Status status;
            {
              py::gil_scoped_release release;
              status = s.step(n);
            }
            if (status != Status::Ok) throw SimulationError(s.fault());
          },
          py::arg("n") = 1, "Advances n physics steps; raises SimulationError on a MuJoCo warning.")
      .def("reset", &Simulator::reset, "Back to the home keyframe (t = 0).")
      .def_property_readonly(
          "step_stats",
          [](const Simulator& s) {
            const auto& st = s.step_stats();
            py::dict out;
            out["steps"] = st.steps;
            out["contacts"] = st.contacts;
            out["constraint_rows"] = st.constraint_rows;
            out["solver_iterations"] = st.solver_iterations;
            return out;
          },
          "Sums since reset()/clear_step_stats() of the steps and per step of the contacts (ncon), "
          "constraint rows (nefc) and Newton iterations (solver_iter)")
      .def("clear_step_stats", &Simulator::clear_step_stats)
      .def(
          "stage_timers",
          [](const Simulator& s) {
            // mjData.timer, accumulated while enable_stage_timers(True) [s] and calls [-].
            static const std::pair<int, const char*> stages[] = {
                {mjTIMER_POSITION, "position"},       {mjTIMER_POS_KINEMATICS, "position/kinematics"},
                {mjTIMER_POS_INERTIA, "position/inertia"}, {mjTIMER_POS_COLLISION, "position/collision"},
                {mjTIMER_POS_MAKE, "position/make"},   {mjTIMER_POS_PROJECT, "position/project"},
                {mjTIMER_VELOCITY, "velocity"},       {mjTIMER_ACTUATION, "actuation"},
                {mjTIMER_ACCELERATION, "acceleration"}, {mjTIMER_CONSTRAINT, "constraint"}};
            py::dict out;
            for (const auto& [id, name] : stages) {
              out[name] = py::make_tuple(s.data()->timer[id].duration, s.data()->timer[id].number);
            }
            return out;
          },
          "MuJoCo's stage timers since reset(): name -> (seconds, calls); zero unless "
          "dlomimic.sim.enable_stage_timers(True) was on. 'position' contains its sub-stages "
          "'position/...'; 'constraint' is the solver.")
      .def("save", &Simulator::save, "A full snapshot (SimState).")
      .def("restore", &Simulator::restore, py::arg("state"))
      .def_property_readonly("nq", &Simulator::nq, "number of generalized positions (mjModel.nq)")
      .def_property_readonly("qpos", &Simulator::qpos,
                             "(nq,) generalized positions mjData.qpos (a copy)")
      .def("set_qpos", &Simulator::set_qpos, py::arg("qpos"),
           "Puts the scene in a recorded configuration: qpos (nq,), zero velocities, mj_forward. "
           "For viewing, not for continuing a run (restore() does that).")
      .def("start_state_log", &Simulator::start_state_log,
           py::arg("rate_hz") = sim::StateLog::kDefaultRateHz, py::arg("capacity") = 256,
           "Logs qpos and the base offset at rate_hz [Hz] (room for capacity samples) from every "
           "step; the current state is the first sample. Drain with take_state_log().")
      .def("stop_state_log", &Simulator::stop_state_log)
      .def_property_readonly(
          "state_log_rate_hz",
          [](const Simulator& s) -> py::object {
            return s.state_log() ? py::float_(s.state_log()->rate_hz()) : py::object(py::none());
          },
          "rate of the running state log [Hz], None when not logging")
      .def(
          "take_state_log",
          [](Simulator& s) -> py::object {
            sim::StateLog* log = s.state_log();
            if (!log) return py::none();
            py::dict out;
            out["t"] = log->times();
            out["qpos"] = log->qpos();
            out["base_offset"] = log->base_offsets();
            out["dropped"] = log->dropped();
            log->clear();
            return out;
          },
          "The state log's samples since the last call, then forgets them: {'t': (K,) [s], 'qpos': "
          "(K, nq), 'base_offset': (K, 3) [dx m, dy m, dyaw rad], 'dropped': samples lost to a "
          "full log since start_state_log}; None when not logging.")
      .def("set_base_offset", &Simulator::set_base_offset, py::arg("dx"), py::arg("dy"), py::arg("dyaw"),
           "Moves the base by dx, dy [m], dyaw [rad] from SceneParams' base pose.")
      .def_property_readonly("base_offset", &Simulator::base_offset, "(dx [m], dy [m], dyaw [rad])")
      .def("set_wrench_noise", &Simulator::set_wrench_noise, py::arg("force_std"), py::arg("torque_std"),
           py::arg("seed"), "Gaussian wrench noise: std [N], [Nm], seed.")
      .def(
          "ee_pose", [](const Simulator& s, const std::string& arm) { return s.ee_pose(arm_from_name(arm)); },
          py::arg("arm"), "(7,) [x y z qw qx qy qz], base frame")
      .def(
          "joint_positions",
          [](const Simulator& s, const std::string& arm) { return s.joint_positions(arm_from_name(arm)); },
          py::arg("arm"), "(7,) [rad]")
      .def(
          "joint_velocities",
          [](const Simulator& s, const std::string& arm) { return s.joint_velocities(arm_from_name(arm)); },
          py::arg("arm"), "(7,) [rad/s]")
      .def(
          "joint_targets",
          [](const Simulator& s, const std::string& arm) { return s.joint_targets(arm_from_name(arm)); },
          py::arg("arm"), "(7,) servo set-points [rad]")
      .def(
          "set_joint_targets",
          [](Simulator& s, const std::string& arm, const Array& q) {
            const Arm a = arm_from_name(arm);
            const Vector7d v = vector_arg<7>(q, "set_joint_targets", "q");
            if (s.set_joint_targets(a, v) != Status::Ok) {
              std::ostringstream msg;
              msg << "set_joint_targets: q must be finite, got [" << v.transpose() << "]";
              throw InvalidSample(msg.str());
            }
          },
          py::arg("arm"), py::arg("q"), "Joint servo set-points (7,) [rad]")
      .def(
          "wrench", [](const Simulator& s, const std::string& arm) { return s.wrench(arm_from_name(arm)); },
          py::arg("arm"), "(6,) external wrench on the end-effector, base frame [N, Nm]")
      .def(
          "set_gripper",
          [](Simulator& s, const std::string& arm, double force) {
            const Arm a = arm_from_name(arm);
            if (!std::isfinite(force)) throw InvalidSample("set_gripper: force must be finite, got " + std::to_string(force));
            if (force < 0) throw ParameterError("set_gripper: force must be >= 0 N (0 = open), got " + std::to_string(force));
            s.set_gripper(a, force);
          },
          py::arg("arm"), py::arg("force"), "0 opens, > 0 closes with that force per finger [N]")
      .def(
          "gripper_command",
          [](const Simulator& s, const std::string& arm) { return s.gripper_command(arm_from_name(arm)); },
          py::arg("arm"), "[N]")
      .def(
          "gripper_opening",
          [](const Simulator& s, const std::string& arm) { return s.gripper_opening(arm_from_name(arm)); },
          py::arg("arm"), "distance between the finger pads [m]")
      .def(
          "grasp_point",
          [](const Simulator& s, const std::string& arm) { return s.grasp_point(arm_from_name(arm)); },
          py::arg("arm"), "arc length held by the fingers [m]; 0 = not holding")
      .def_property_readonly("tube_segments", &Simulator::tube_segments)
      .def_property_readonly("tube_segment_length", &Simulator::tube_segment_length, "[m]")
      .def(
          "tube_centerline",
          [](const Simulator& s, const std::string& frame) { return s.tube_centerline(frame_from_name(frame)); },
          py::arg("frame") = "world", "(N+1, 3) tube axis points from arc length 0 [m]")
      .def(
          "set_tube_pose",
          [](Simulator& s, const Vector7& pose, const std::string& frame) { s.set_tube_pose(pose, frame_from_name(frame)); },
          py::arg("pose"), py::arg("frame") = "world",
          "Straight tube at rest: arc length 0 at pose (7,), axis along the pose's x axis.")
      .def("constraint_status", &Simulator::constraint_status,
           "Per constraint: does the tube centerline pass through its gap?")
      .def("testbed_pose", &Simulator::testbed_pose, "(7,) table-top frame in the base frame")
      .def(
          "constraint_pose",
          [](const Simulator& s, int i, const std::string& frame) { return s.constraint_pose(i, frame_from_name(frame)); },
          py::arg("i"), py::arg("frame") = "world", "(7,) constraint frame")
      .def("base_pose", &Simulator::base_pose, "(7,) base frame in the world")
      .def("facts", &sim::scene_facts, "SceneFacts read back from the compiled model.");
}

}  // namespace dlomimic::bindings
