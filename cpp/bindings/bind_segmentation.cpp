#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdio>

#include "arrays.hpp"
#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/planning/segmentation.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace dlomimic::bindings {

namespace {

Eigen::Map<const Eigen::VectorXd> as_series(const Array& a, const char* name) {
  if (a.ndim() != 1) {
    throw ParameterError(std::string(name) + " must have shape (T,), got " + shape_of(a));
  }
  return {a.data(), static_cast<Eigen::Index>(a.shape(0))};
}

Eigen::Map<const PositionSeries> as_positions(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) {
    throw ParameterError(std::string(name) + " must have shape (T, 3), got " + shape_of(a));
  }
  return {a.data(), static_cast<Eigen::Index>(a.shape(0)), 3};
}

}  // namespace

void bind_segmentation(py::module_& m) {
  py::class_<SegmentationParams>(m, "SegmentationParams",
                                 "Parameters of the segmentation rule (docs/plan_extraction.md).")
      .def(py::init([](double min_duration, double speed_threshold) {
             const SegmentationParams params{min_duration, speed_threshold};
             params.validate();  // bad values fail here, not at the first segment() call
             return params;
           }),
           py::kw_only(), "min_duration"_a = SegmentationParams{}.min_duration,
           "speed_threshold"_a = SegmentationParams{}.speed_threshold)
      .def_readwrite("min_duration", &SegmentationParams::min_duration,
                     "Debouncing and folding time [s]: flips of y and segments shorter than this "
                     "are ignored / folded into a neighbour.")
      .def_readwrite("speed_threshold", &SegmentationParams::speed_threshold,
                     "End-effector speed above which an arm counts as moving [m/s].")
      .def("validate", &SegmentationParams::validate)
      .def("__repr__", [](const SegmentationParams& p) {
        char buffer[128];
        std::snprintf(buffer, sizeof buffer, "SegmentationParams(min_duration=%g, speed_threshold=%g)",
                      p.min_duration, p.speed_threshold);
        return std::string(buffer);
      });

  py::class_<Segment>(m, "Segment", "A time span [start, end] of constant combined state.")
      .def(py::init([](double start, double end, const std::string& left, const std::string& right) {
             return Segment{start, end, primitive_from_letter(left), primitive_from_letter(right)};
           }),
           "start"_a, "end"_a, "left"_a, "right"_a)
      .def_readonly("start", &Segment::start, "Start time [s].")
      .def_readonly("end", &Segment::end, "End time [s].")
      .def_property_readonly(
          "left", [](const Segment& s) { return std::string(1, to_letter(s.left)); },
          "State of the left arm: 'G', 'S', 'M' or 'I'.")
      .def_property_readonly(
          "right", [](const Segment& s) { return std::string(1, to_letter(s.right)); },
          "State of the right arm: 'G', 'S', 'M' or 'I'.")
      .def("__eq__", [](const Segment& a, const Segment& b) {
        return a.start == b.start && a.end == b.end && a.left == b.left && a.right == b.right;
      })
      .def("__repr__", [](const Segment& s) {
        char buffer[128];
        std::snprintf(buffer, sizeof buffer, "Segment(start=%.3f, end=%.3f, left='%c', right='%c')",
                      s.start, s.end, to_letter(s.left), to_letter(s.right));
        return std::string(buffer);
      });

  m.def(
      "segment",
      [](const Array& t, const Array& y_left, const Array& y_right, const Array& pos_left,
         const Array& pos_right, const py::object& params) {
        const auto t_map = as_series(t, "t");
        const auto yl = as_series(y_left, "y_left");
        const auto yr = as_series(y_right, "y_right");
        const auto pl = as_positions(pos_left, "pos_left");
        const auto pr = as_positions(pos_right, "pos_right");
        const SegmentationParams p =
            params.is_none() ? SegmentationParams{} : params.cast<SegmentationParams>();
        py::gil_scoped_release release;
        return segment(t_map, yl, yr, pl, pr, p);
      },
      "t"_a, "y_left"_a, "y_right"_a, "pos_left"_a, "pos_right"_a, "params"_a = py::none(),
      "Segments a demonstration into combined states (G/S/M/I per arm).\n\n"
      "t (T,) strictly increasing [s]; y_left, y_right (T,) grasp points (arc length [m], 0 = not "
      "grasped); pos_left, pos_right (T, 3) end-effector positions [m]; params: "
      "SegmentationParams or None for the defaults. Returns list[Segment] covering [t[0], t[-1]]. "
      "Raises ParameterError on bad input or an inadmissible demonstration (naming the time).");

  m.def("admissible_transitions", &admissible_transitions,
        "The edges of the combined state machine as (from, to) pairs of two-letter states "
        "(left letter first), e.g. ('SG', 'IM').");
}

}  // namespace dlomimic::bindings
