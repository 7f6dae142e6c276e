#pragma once
// Argument checks shared by the binding files: shapes are checked here with the GIL held and
// raise dlomimic.ParameterError; non-finite per-cycle inputs reported by the C++ Status become
// dlomimic.InvalidSample naming the argument and what was received.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic::bindings {

using Array = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

inline std::string shape_of(const pybind11::array& a) {
  std::string s = "(";
  for (pybind11::ssize_t i = 0; i < a.ndim(); ++i) {
    s += std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : (i + 1 < a.ndim() ? ", " : ""));
  }
  return s + ")";
}

//! A (N,) float array as an Eigen vector; ParameterError "<where>: <name> must have shape
//! (N,)<layout>, got <shape>" (layout e.g. " [x y z qw qx qy qz]").
template <int N>
Eigen::Matrix<double, N, 1> vector_arg(const Array& a, const char* where, const char* name,
                                       const char* layout = "") {
  if (a.ndim() != 1 || a.shape(0) != N) {
    throw ParameterError(std::string(where) + ": " + name + " must have shape (" +
                         std::to_string(N) + ",)" + layout + ", got " + shape_of(a));
  }
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(a.data());
}

//! A (3, 3) float array as an Eigen matrix.
inline Matrix3 matrix3_arg(const Array& a, const char* where, const char* name) {
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) {
    throw ParameterError(std::string(where) + ": " + name + " must have shape (3, 3), got " +
                         shape_of(a));
  }
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(a.data());
}

//! Property getters that return a copy of an Eigen value (a const member function returning a
//! reference, or a data member): a bound array property never hands out a view of C++ state that
//! the next step() overwrites (pybind11's default for references). Use with def_property_readonly,
//! or with def_property and assign_to() in place of def_readwrite.
template <class C, class T>
auto copy_of(const T& (C::*getter)() const) {
  return [getter](const C& self) { return T((self.*getter)()); };
}
template <class C, class T>
auto copy_of(T C::*member) {
  return [member](const C& self) { return T(self.*member); };
}
//! The setter that goes with copy_of(member).
template <class C, class T>
auto assign_to(T C::*member) {
  return [member](C& self, const T& value) { self.*member = value; };
}

//! Raises InvalidSample for the argument `fault` (as named by the C++ fault()) with its value.
[[noreturn]] inline void throw_invalid_sample(const std::string& where, const std::string& fault,
                                              pybind11::handle value) {
  const std::string received = pybind11::repr(value);
  std::string requirement = "must be finite";
  if (fault == "dt") requirement = "must be finite and > 0 [s]";
  if (fault == "pose" || fault == "pose_d") requirement = "must be finite with a non-zero quaternion";
  throw InvalidSample(where + ": " + fault + " " + requirement + ", got " + received);
}

}  // namespace dlomimic::bindings
