#pragma once
// The pybind11 trampoline that lets Python subclass dlomimic.RobotInterface: every virtual call of
// the C++ loop (TaskRunner, with the GIL released) takes the GIL, calls the Python method and
// converts what it returns.
//
// - Lifetimes: the C++ interface returns `const ArmState&` and `const std::string&`; the trampoline
//   stores the converted value in itself and returns a reference to that copy, valid until the
//   next call of the same method.
// - Per cycle: state(arm) and time() are asked from Python once per control cycle (the cache is
//   cleared by step()): the TaskRunner reads them several times a cycle, and a robot's state only
//   changes when it steps.
// - Errors: a Python exception in a method becomes dlomimic::RobotError naming the call
//   ("RobotInterface.step() raised RuntimeError: ..."), so does a return value of the wrong type or
//   shape; KeyboardInterrupt passes through unchanged (run_plan turns it into `interrupted`). The
//   exception leaves the C++ loop (the TaskRunner marks itself stopped, task_runner.hpp).
// - Return values: command_pose / command_gripper / step return None or True (Ok), False
//   (InvalidInput: the command was rejected) or a dlomimic.core.Status.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <array>
#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic::bindings {

class PyRobotInterface : public RobotInterface {
 public:
  using RobotInterface::RobotInterface;

  double time() const override {
    if (!have_time_) {
      pybind11::gil_scoped_acquire gil;
      time_ = convert<double>("time", "a float [s]", invoke("time"));
      have_time_ = true;
    }
    return time_;
  }
  double period() const override {
    pybind11::gil_scoped_acquire gil;
    return convert<double>("period", "a float [s]", invoke("period"));
  }
  const ArmState& state(Arm arm) const override {
    const auto a = static_cast<std::size_t>(arm);
    if (!have_state_[a]) {
      pybind11::gil_scoped_acquire gil;
      state_[a] = convert<ArmState>("state", "a dlomimic.ArmState", invoke("state", to_string(arm)));
      have_state_[a] = true;
    }
    return state_[a];
  }
  Vector7 testbed_pose_estimate() const override {
    pybind11::gil_scoped_acquire gil;
    return convert<Vector7>("testbed_pose_estimate", "a (7,) pose", invoke("testbed_pose_estimate"));
  }
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override {
    pybind11::gil_scoped_acquire gil;
    const Vector7 copy = pose;  // Python gets its own array, never a view of the caller's memory
    return status_of("command_pose", invoke("command_pose", to_string(arm), copy));
  }
  Status command_gripper(Arm arm, double force) override {
    pybind11::gil_scoped_acquire gil;
    return status_of("command_gripper", invoke("command_gripper", to_string(arm), force));
  }
  Status step() override {
    have_state_ = {false, false};
    have_time_ = false;
    pybind11::gil_scoped_acquire gil;
    return status_of("step", invoke("step"));
  }
  const std::string& fault() const override {
    pybind11::gil_scoped_acquire gil;
    fault_ = convert<std::string>("fault", "a str", invoke("fault"));
    return fault_;
  }

 private:
  // Calls the Python override `name` (the GIL must be held).
  template <class... Args>
  pybind11::object invoke(const char* name, Args&&... args) const {
    const pybind11::function override =
        pybind11::get_override(static_cast<const RobotInterface*>(this), name);
    if (!override) {
      throw RobotError(std::string("RobotInterface.") + name +
                       "() is not implemented by the Python subclass");
    }
    try {
      return override(std::forward<Args>(args)...);
    } catch (pybind11::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) throw;
      // "Type: message" (what() would add the whole traceback).
      const std::string type = pybind11::str(e.type().attr("__name__"));
      const std::string message = pybind11::str(e.value());
      throw RobotError(std::string("RobotInterface.") + name + "() raised " + type +
                       (message.empty() ? "" : ": " + message));
    }
  }
  template <class T>
  static T convert(const char* name, const char* expected, const pybind11::object& value) {
    try {
      return value.cast<T>();
    } catch (const pybind11::cast_error&) {
      throw RobotError(std::string("RobotInterface.") + name + "() must return " + expected +
                       ", got " + pybind11::repr(value).cast<std::string>());
    }
  }
  static Status status_of(const char* name, const pybind11::object& value) {
    if (value.is_none()) return Status::Ok;
    if (pybind11::isinstance<pybind11::bool_>(value)) {
      return value.cast<bool>() ? Status::Ok : Status::InvalidInput;
    }
    return convert<Status>(name, "None, a bool or a dlomimic.core.Status", value);
  }

  mutable std::array<ArmState, 2> state_;
  mutable std::array<bool, 2> have_state_{};
  mutable double time_ = 0.0;
  mutable bool have_time_ = false;
  mutable std::string fault_;
};

}  // namespace dlomimic::bindings
