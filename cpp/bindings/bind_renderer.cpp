#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <unordered_map>

#include "bindings.hpp"
#include "dlomimic/error.hpp"
#include "dlomimic/sim/renderer.hpp"
#include "dlomimic/sim/simulator.hpp"

namespace py = pybind11;
using namespace pybind11::literals;

namespace dlomimic::bindings {

void bind_renderer(py::module_& m) {
  using sim::Renderer;
  using sim::RgbdFrame;
  using sim::Simulator;

  // CameraIntrinsics is bound by bind_scene (must run before bind_renderer).
  py::class_<RgbdFrame>(m, "RgbdFrame",
                        "One RGB-D frame: rgb (H, W, 3) uint8 top row first, depth (H, W) float32 "
                        "[m] along the optical axis, intrinsics, and the camera pose in the world "
                        "(camera x right, y up, looking along -z).")
      .def_property_readonly(
          "rgb",
          [](py::object self) {
            auto& f = self.cast<RgbdFrame&>();
            return py::array_t<std::uint8_t>({f.height, f.width, 3}, f.rgb.data(), self);
          },
          "(H, W, 3) uint8, a view of the frame's buffer")
      .def_property_readonly(
          "depth",
          [](py::object self) {
            auto& f = self.cast<RgbdFrame&>();
            return py::array_t<float>({f.height, f.width}, f.depth.data(), self);
          },
          "(H, W) float32 optical-axis depth [m] (a writeable view); no geometry = far plane")
      .def_readonly("intrinsics", &RgbdFrame::intrinsics)
      .def_property_readonly("camera_pose", &RgbdFrame::camera_pose,
                             "(7,) camera pose in the world [x y z qw qx qy qz]")
      .def_readonly("camera_position", &RgbdFrame::camera_position, "(3,) world [m]")
      .def_readonly("camera_rotation", &RgbdFrame::camera_rotation,
                    "(3, 3) world_R_camera; columns = camera x, y, z axes in the world")
      .def_readonly("znear", &RgbdFrame::znear, "near clipping plane [m]")
      .def_readonly("zfar", &RgbdFrame::zfar, "far clipping plane [m]")
      .def_readonly("width", &RgbdFrame::width)
      .def_readonly("height", &RgbdFrame::height)
      .def(
          "backproject",
          [](const RgbdFrame& f, double u, double v, double depth) {
            return sim::backproject(f, u, v, depth);
          },
          "u"_a, "v"_a, "depth"_a,
          "World point (3,) [m] seen at pixel (u, v) [px] (column, row) with depth [m].")
      .def(
          "backproject_pixels",
          [](const RgbdFrame& f, const Eigen::Ref<const sim::PixelArray>& uv,
             const Eigen::Ref<const Eigen::VectorXd>& depth) {
            return sim::backproject_pixels(f, uv, depth);
          },
          "uv"_a, "depth"_a, "World points (N, 3) [m] of pixels uv (N, 2) [px] with depths (N,) [m].")
      .def("add_depth_noise", &sim::add_depth_noise, "sigma"_a, "seed"_a,
           "Adds seeded zero-mean Gaussian noise of std sigma [m] to the depth image in place.");

  py::class_<Renderer>(m, "Renderer",
                       "Headless offscreen RGB-D renderer (OSMesa) of a Simulator's model; one GL "
                       "context per Renderer. A process uses either Renderers or a Viewer window.")
      .def(py::init([](const Simulator& simulator, int width, int height) {
             return std::make_unique<Renderer>(simulator.model(), width, height);
           }),
           "simulator"_a, "width"_a = 640, "height"_a = 480, py::keep_alive<1, 2>())
      .def(
          "render",
          [](Renderer& renderer, const Simulator& simulator, const std::string& camera) {
            if (simulator.model() != renderer.model()) {
              throw ParameterError("Renderer.render: the simulator is not the one this renderer "
                                   "was created for");
            }
            py::gil_scoped_release release;
            return renderer.render(simulator.data(), camera);
          },
          "simulator"_a, "camera"_a = "head",
          "Renders the simulator's current state from the named camera -> RgbdFrame.")
      .def_property_readonly("camera_names", &Renderer::camera_names)
      .def_property_readonly("width", &Renderer::width)
      .def_property_readonly("height", &Renderer::height);

  // Simulator.render_rgbd: one Renderer per live Simulator, created on first use at the model's
  // offscreen size (= the scene's camera size) and dropped when the Simulator object dies (weakref
  // callback; the Renderer never touches the model in its destructor). Not a keep_alive: that
  // would make the cache keep every Simulator alive.
  struct Cached {
    std::unique_ptr<Renderer> renderer;
    py::object weakref;
  };
  static auto* cache = new std::unordered_map<const Simulator*, Cached>();  // lives to exit
  py::object simulator_class = m.attr("Simulator");
  simulator_class.attr("render_rgbd") = py::cpp_function(
      [](py::object self, const std::string& camera, double depth_noise, std::uint64_t seed) {
        const Simulator& simulator = self.cast<const Simulator&>();
        auto found = cache->find(&simulator);
        if (found == cache->end()) {
          const mjModel* model = simulator.model();
          Cached entry;
          entry.renderer = std::make_unique<Renderer>(model, model->vis.global.offwidth,
                                                      model->vis.global.offheight);
          const Simulator* key = &simulator;
          entry.weakref = py::weakref(self, py::cpp_function([key](py::handle) { cache->erase(key); }));
          found = cache->emplace(key, std::move(entry)).first;
        }
        Renderer& renderer = *found->second.renderer;
        RgbdFrame frame;
        {
          py::gil_scoped_release release;
          renderer.render(simulator.data(), camera, frame);
        }
        sim::add_depth_noise(frame, depth_noise, seed);
        return frame;
      },
      py::name("render_rgbd"), py::is_method(simulator_class), "camera"_a = "head",
      "depth_noise"_a = 0.0, "seed"_a = 0,
      "Renders the current state from the named camera at the scene's camera size -> RgbdFrame "
      "(rgb (H, W, 3) uint8, depth (H, W) float32 [m], intrinsics, camera_pose (7,) world, "
      "backproject(u, v, depth), backproject_pixels(uv, depth)). depth_noise: std of seeded "
      "Gaussian noise added to the depth [m]. Unknown camera -> ParameterError listing the "
      "valid ones.");
}

}  // namespace dlomimic::bindings
