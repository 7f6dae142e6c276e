#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/scene.hpp"

namespace py = pybind11;

namespace dlomimic::bindings {
namespace {

using sim::ConstraintPlacement;
using sim::SceneParams;
using sim::TubeMarker;

std::string valid_fields() {
  std::string s;
  for (const auto& f : sim::scene_fields()) s += std::string(f.name) + ", ";
  return s + "markers, constraints";
}

TubeMarker marker_from(py::handle h) {
  if (py::isinstance<py::dict>(h)) {
    TubeMarker mk;
    for (auto item : h.cast<py::dict>()) {
      const auto key = item.first.cast<std::string>();
      if (key == "arc_length") mk.arc_length = item.second.cast<double>();
      else if (key == "color_a") mk.color_a = item.second.cast<std::array<double, 3>>();
      else if (key == "color_b") mk.color_b = item.second.cast<std::array<double, 3>>();
      else throw ParameterError("unknown TubeMarker field '" + key + "'; valid fields are arc_length, color_a, color_b");
    }
    return mk;
  }
  return h.cast<TubeMarker>();
}

ConstraintPlacement constraint_from(py::handle h) {
  if (py::isinstance<py::dict>(h)) {
    ConstraintPlacement c;
    for (auto item : h.cast<py::dict>()) {
      const auto key = item.first.cast<std::string>();
      if (key == "x") c.x = item.second.cast<double>();
      else if (key == "y") c.y = item.second.cast<double>();
      else if (key == "yaw") c.yaw = item.second.cast<double>();
      else throw ParameterError("unknown ConstraintPlacement field '" + key + "'; valid fields are x, y, yaw");
    }
    return c;
  }
  return h.cast<ConstraintPlacement>();
}

SceneParams params_from_kwargs(const py::dict& kwargs) {
  SceneParams p;
  py::object obj = py::cast(p);
  for (auto item : kwargs) {
    const auto key = item.first.cast<std::string>();
    if (key == "markers") {
      std::vector<TubeMarker> markers;
      for (auto m : item.second) markers.push_back(marker_from(m));
      obj.attr("markers") = markers;
    } else if (key == "constraints") {
      std::vector<ConstraintPlacement> constraints;
      for (auto c : item.second) constraints.push_back(constraint_from(c));
      obj.attr("constraints") = constraints;
    } else {
      bool known = false;
      for (const auto& f : sim::scene_fields()) known = known || f.name == key;
      if (!known) throw ParameterError("unknown SceneParams field '" + key + "'; valid fields are " + valid_fields());
      obj.attr(key.c_str()) = item.second;
    }
  }
  return obj.cast<SceneParams>();
}

py::dict params_to_dict(const SceneParams& p) {
  py::dict d;
  for (const auto& f : sim::scene_fields()) {
    if (f.real != nullptr) d[f.name] = p.*f.real;
    else d[f.name] = p.*f.integer;
  }
  py::list markers, constraints;
  for (const auto& mk : p.markers) {
    py::dict m;
    m["arc_length"] = mk.arc_length;
    m["color_a"] = py::list(py::cast(mk.color_a));
    m["color_b"] = py::list(py::cast(mk.color_b));
    markers.append(m);
  }
  for (const auto& c : p.constraints) {
    py::dict e;
    e["x"] = c.x;
    e["y"] = c.y;
    e["yaw"] = c.yaw;
    constraints.append(e);
  }
  d["markers"] = markers;
  d["constraints"] = constraints;
  return d;
}

}  // namespace

void bind_scene(py::module_& m) {
  py::class_<TubeMarker>(m, "TubeMarker", "A two-coloured ring marker on the tube.")
      .def(py::init([](double arc_length, std::array<double, 3> color_a, std::array<double, 3> color_b) {
             return TubeMarker{arc_length, color_a, color_b};
           }),
           py::arg("arc_length"), py::arg("color_a") = std::array<double, 3>{1.0, 0.0, 0.0},
           py::arg("color_b") = std::array<double, 3>{0.0, 1.0, 0.0})
      .def_readwrite("arc_length", &TubeMarker::arc_length, "centre of the ring along the tube [m]")
      .def_readwrite("color_a", &TubeMarker::color_a, "RGB of the half towards arc length 0 [0..1]")
      .def_readwrite("color_b", &TubeMarker::color_b, "RGB of the other half [0..1]")
      .def("__repr__", [](const TubeMarker& mk) {
        return "TubeMarker(arc_length=" + std::to_string(mk.arc_length) + ")";
      });

  py::class_<ConstraintPlacement>(m, "ConstraintPlacement",
                                  "Gap centre (x, y) [m] and yaw [rad] of a wall pair, testbed frame.")
      .def(py::init([](double x, double y, double yaw) { return ConstraintPlacement{x, y, yaw}; }),
           py::arg("x") = 0.0, py::arg("y") = 0.0, py::arg("yaw") = 0.0)
      .def_readwrite("x", &ConstraintPlacement::x, "[m]")
      .def_readwrite("y", &ConstraintPlacement::y, "[m]")
      .def_readwrite("yaw", &ConstraintPlacement::yaw, "[rad]");

  py::class_<SceneParams> params(m, "SceneParams",
                                 "Every number that defines the scene; defaults = the paper's setup. "
                                 "SceneParams(**fields), to_dict(), SceneParams.from_dict(d).");
  params.def(py::init([](py::kwargs kwargs) { return params_from_kwargs(kwargs); }))
      .def_static("from_dict", [](const py::dict& d) { return params_from_kwargs(d); }, py::arg("d"),
                  "From a dict as written by to_dict() (unknown keys raise ParameterError).")
      .def("to_dict", &params_to_dict, "A JSON-able dict of every field.")
      .def("validate", [](const SceneParams& p) { sim::validate(p); },
           "Raises ParameterError naming the first invalid field.")
      .def("__eq__", [](const SceneParams& a, const SceneParams& b) {
        return params_to_dict(a).equal(params_to_dict(b));
      })
      .def("__repr__", [](const SceneParams& p) {
        return "SceneParams(" + py::repr(params_to_dict(p)).cast<std::string>() + ")";
      });
  // The scalar fields from the one table (scene_fields()); the two lists by hand.
  for (const sim::SceneField& f : sim::scene_fields()) {
    const std::string doc = std::string(f.doc) + " [" + f.unit + "]";
    if (f.real != nullptr) {
      params.def_property(f.name, [m = f.real](const SceneParams& p) { return p.*m; },
                          [m = f.real](SceneParams& p, double v) { p.*m = v; }, doc.c_str());
    } else {
      params.def_property(f.name, [m = f.integer](const SceneParams& p) { return p.*m; },
                          [m = f.integer](SceneParams& p, int v) { p.*m = v; }, doc.c_str());
    }
  }
  params.def_readwrite("constraints", &SceneParams::constraints, "list of ConstraintPlacement (testbed frame)");
  params.def_readwrite("markers", &SceneParams::markers, "list of TubeMarker");
  params.def_static(
      "fields",
      [] {
        const SceneParams defaults;
        py::list out;
        for (const sim::SceneField& f : sim::scene_fields()) {
          py::dict row;
          row["name"] = f.name;
          row["type"] = f.real != nullptr ? "float" : "int";
          row["default"] = f.real != nullptr ? py::object(py::float_(defaults.*f.real)) : py::object(py::int_(defaults.*f.integer));
          row["unit"] = f.unit;
          row["doc"] = f.doc;
          out.append(row);
        }
        return out;
      },
      "The scalar fields in declaration order: dicts of name, type ('float' | 'int'), default, unit, "
      "doc (the one table behind the keywords, to_dict/from_dict and docs/scene_params.md).");

  py::class_<sim::CameraIntrinsics>(m, "CameraIntrinsics", "Pinhole intrinsics [px].")
      .def_readonly("width", &sim::CameraIntrinsics::width)
      .def_readonly("height", &sim::CameraIntrinsics::height)
      .def_readonly("fx", &sim::CameraIntrinsics::fx)
      .def_readonly("fy", &sim::CameraIntrinsics::fy)
      .def_readonly("cx", &sim::CameraIntrinsics::cx)
      .def_readonly("cy", &sim::CameraIntrinsics::cy)
      .def_readonly("fovy", &sim::CameraIntrinsics::fovy, "[deg]");

  m.def("generate_mjcf", &sim::generate_mjcf, py::arg("params") = SceneParams(),
        "The MJCF text of the scene (raises ParameterError for invalid parameters).");
  m.def("camera_intrinsics", &sim::camera_intrinsics, py::arg("width"), py::arg("height"),
        py::arg("fovy"), "Pinhole intrinsics of a camera with vertical field of view fovy [deg].");
  m.def("home_posture", &sim::home_posture, py::arg("left"), "(7,) home joint angles [rad].");
  m.def("constraint_layout", &sim::constraint_layout, py::arg("name"),
        "The constraints of a named testbed layout ('offset', the default, or 'inline', both on "
        "one line): a list of ConstraintPlacement for SceneParams.constraints.");
  m.attr("CONSTRAINT_LAYOUTS") = sim::constraint_layout_names();
  m.attr("ARM_JOINT_LIMITS") = sim::kArmJointLimits;
  m.attr("ARM_JOINT_VELOCITY_LIMITS") = sim::kArmJointVelocityLimits;
  m.attr("ARM_JOINT_TORQUE_LIMITS") = sim::kArmJointTorqueLimits;
}

}  // namespace dlomimic::bindings
