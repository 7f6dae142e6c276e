#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/simulator.hpp"
#include "dlomimic/sim/viewer.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace dlomimic::bindings {

void bind_viewer(py::module_& m) {
  using sim::KeyEvent;
  using sim::Simulator;
  using sim::Viewer;

  py::class_<KeyEvent>(m, "KeyEvent", "A key event: GLFW key code, action (0 release, 1 press, "
                                      "2 repeat), modifier bits (1 shift, 2 control, 4 alt).")
      .def_readonly("key", &KeyEvent::key)
      .def_readonly("action", &KeyEvent::action)
      .def_readonly("mods", &KeyEvent::mods)
      .def("__repr__", [](const KeyEvent& e) {
        return "KeyEvent(key=" + std::to_string(e.key) + ", action=" + std::to_string(e.action) +
               ", mods=" + std::to_string(e.mods) + ")";
      });

  py::class_<Viewer>(m, "Viewer", (std::string("Interactive GLFW window showing a Simulator; the "
                                               "caller steps the simulation and calls render() "
                                               "per frame.\n") +
                                   sim::viewer_controls_help()).c_str())
      .def(py::init([](const Simulator& simulator, int width, int height, const std::string& title,
                       int max_user_geoms) {
             sim::ViewerOptions options;
             options.width = width;
             options.height = height;
             options.title = title;
             options.max_user_geoms = max_user_geoms;
             return std::make_unique<Viewer>(simulator.model(), simulator.data(), options);
           }),
           "simulator"_a, "width"_a = 1200, "height"_a = 800, "title"_a = "dlomimic",
           "max_user_geoms"_a = 100, py::keep_alive<1, 2>())
      .def("render", &Viewer::render, py::call_guard<py::gil_scoped_release>(),
           "Draws the current state, swaps, processes events (GIL released: the swap may wait for "
           "vsync); False once the window is closed.")
      .def("is_open", &Viewer::is_open)
      .def("close", &Viewer::close)
      .def("poll_keys", &Viewer::poll_keys, "The KeyEvents since the previous call.")
      .def("key_down", &Viewer::key_down, "key"_a, "Whether a key (GLFW code) is held down.")
      .def("set_overlay", &Viewer::set_overlay, "text"_a, "Top-left overlay text ('' clears).")
      .def("add_arrow", &Viewer::add_arrow, "start"_a, "end"_a, "width"_a = 0.005,
           "rgba"_a = std::array<float, 4>{1.0f, 0.2f, 0.2f, 1.0f},
           "Adds an arrow from start (3,) to end (3,) [m, world], shaft radius width [m].")
      .def("clear_geoms", &Viewer::clear_geoms)
      .def_property_readonly("paused", &Viewer::paused, "Space toggles it.")
      .def("set_camera", py::overload_cast<int>(&Viewer::set_camera), "camera_id"_a,
           "-1 = free camera, else a model camera id.")
      .def("set_camera", py::overload_cast<const std::string&>(&Viewer::set_camera), "name"_a,
           "A model camera by name.")
      .def(
          "read_pixels",
          [](Viewer& viewer) {
            int width = 0, height = 0;
            std::vector<std::uint8_t> pixels = viewer.read_pixels(width, height);
            py::array_t<std::uint8_t> out({height, width, 3});
            std::copy(pixels.begin(), pixels.end(), out.mutable_data());
            return out;
          },
          "Renders the current state and returns it as (H, W, 3) uint8, top row first.");
  m.attr("VIEWER_CONTROLS") = sim::viewer_controls_help();
}

}  // namespace dlomimic::bindings
