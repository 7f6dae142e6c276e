#pragma once
// Set-up validation shared by cpp/src (internal: not installed, not part of the API), in namespace
// dlomimic::require (`require::positive("GraspMotionParams.lift", lift, " m")`). Every check
// throws ParameterError with one wording, "<what> must be <requirement>, got <value>", where
// <what> names the struct and field ("GraspMotionParams.lift") and the value is printed as
// std::ostream prints a double (6 significant digits: "-1", "0.5", "nan"). Never used on the
// 1 kHz path (it throws and allocates).
#include <cmath>
#include <sstream>
#include <string>

#include "dlomimic/error.hpp"

namespace dlomimic::require {

//! The value as the messages print it (std::ostream's default format).
inline std::string format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

//! Throws ParameterError "<what> must be <requirement>, got <value>".
[[noreturn]] inline void fail(const std::string& what, const std::string& requirement, double value) {
  throw ParameterError(what + " must be " + requirement + ", got " + format(value));
}

//! Throws unless ok: "<what> must be <requirement>, got <value>".
inline void that(bool ok, const std::string& what, double value, const std::string& requirement) {
  if (!ok) fail(what, requirement, value);
}

//! Finite and > 0; `unit` follows the bound in the message (" N" -> "finite and > 0 N").
inline void positive(const std::string& what, double value, const char* unit = "") {
  that(std::isfinite(value) && value > 0.0, what, value, std::string("finite and > 0") + unit);
}

//! Finite and >= 0; `unit` follows the bound in the message (" s" -> "finite and >= 0 s").
inline void non_negative(const std::string& what, double value, const char* unit = "") {
  that(std::isfinite(value) && value >= 0.0, what, value, std::string("finite and >= 0") + unit);
}

}  // namespace dlomimic::require
