#pragma once
// The set-up path of dlomimic throws these (bad parameters, sizes, names, files); the 1 kHz path
// never throws and reports a Status instead. Each type is bound once to a Python exception of the
// same name (see cpp/bindings/bind_error.cpp).
#include <stdexcept>
#include <string>

namespace dlomimic {

//! Base of every dlomimic error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! A parameter or set-up input is invalid; the message names the field and the value received.
//! Python: dlomimic.ParameterError (a ValueError).
class ParameterError : public Error {
 public:
  using Error::Error;
};

//! A per-cycle input (pose, wrench, error) is not finite. Only the Python wrappers throw it; the
//! C++ per-cycle calls return Status::InvalidInput instead. Python: dlomimic.InvalidSample.
class InvalidSample : public Error {
 public:
  using Error::Error;
};

//! The safety layer stopped an arm (contact force, speed). Python: dlomimic.SafetyError.
class SafetyError : public Error {
 public:
  using Error::Error;
};

//! The physics engine reported a problem (instability, buffer overflow). Python:
//! dlomimic.SimulationError.
class SimulationError : public Error {
 public:
  using Error::Error;
};

//! A robot backend failed outside its per-cycle contract: a Python RobotInterface method raised or
//! returned the wrong type (the message names the call and the exception). It leaves the C++ loop;
//! run_plan stops the robot and reports `robot_fault`. Python: dlomimic.RobotError (a RuntimeError).
class RobotError : public Error {
 public:
  using Error::Error;
};

//! Result of a per-cycle call. Ok means the output is fresh; anything else means the caller got
//! the last safe output and should look at why.
enum class Status {
  Ok = 0,
  InvalidInput,  //!< an input was NaN/Inf; the state was left unchanged
  Finished,      //!< the reference is exhausted; the output holds the final set-point
  SafetyStop,    //!< the safety layer stopped an arm; the robot holds position
  PhysicsError,  //!< the physics engine reported a warning; the state is not to be trusted
};

//! Human-readable name of a Status ("ok", "invalid_input", "finished").
const char* to_string(Status status);

}  // namespace dlomimic
