#include "dlomimic/sim/renderer.hpp"

#include <GL/osmesa.h>
#include <dlfcn.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <mutex>
#include <random>
#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/sim/gl_platform.hpp"
#include "validate.hpp"

namespace dlomimic::sim {
namespace {

// OSMesa entry points, resolved once from libOSMesa. It is opened RTLD_GLOBAL: MuJoCo's GL loader
// looks for eglGetProcAddress, then OSMesaGetProcAddress, then glXGetProcAddressARB among the global
// symbols, and other modules (Debian's cv2 links libGL) may have put GLX there; with OSMesa's
// symbols global it finds OSMesa before GLX.
struct OSMesaApi {
  OSMesaContext (*create_context_ext)(GLenum, GLint, GLint, GLint, OSMesaContext) = nullptr;
  GLboolean (*make_current)(OSMesaContext, void*, GLenum, GLsizei, GLsizei) = nullptr;
  void (*destroy_context)(OSMesaContext) = nullptr;
};

const OSMesaApi& osmesa_api() {
  static OSMesaApi api;
  static std::string failure;
  static std::once_flag once;
  std::call_once(once, [] {
    void* library = nullptr;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
      library = dlopen(name, RTLD_NOW | RTLD_GLOBAL);
      if (library) break;
    }
    if (!library) {
      failure = std::string("cannot load libOSMesa (install libosmesa6): ") + dlerror();
      return;
    }
    api.create_context_ext = reinterpret_cast<decltype(api.create_context_ext)>(
        dlsym(library, "OSMesaCreateContextExt"));
    api.make_current =
        reinterpret_cast<decltype(api.make_current)>(dlsym(library, "OSMesaMakeCurrent"));
    api.destroy_context =
        reinterpret_cast<decltype(api.destroy_context)>(dlsym(library, "OSMesaDestroyContext"));
    if (!api.create_context_ext || !api.make_current || !api.destroy_context) {
      failure = "libOSMesa lacks OSMesaCreateContextExt/OSMesaMakeCurrent/OSMesaDestroyContext";
    }
  });
  if (!failure.empty()) throw Error(failure);
  return api;
}

std::string join_camera_names(const std::vector<std::string>& names) {
  if (names.empty()) return "(the model has no cameras)";
  std::string out;
  for (const auto& name : names) out += (out.empty() ? "'" : ", '") + name + "'";
  return out;
}

}  // namespace

struct Renderer::Gl {
  OSMesaContext context = nullptr;
  // OSMesa's default framebuffer; MuJoCo draws into its own offscreen FBO, so this stays small.
  std::vector<unsigned char> buffer = std::vector<unsigned char>(4 * 64 * 64);

  void make_current() const {
    if (!osmesa_api().make_current(context, const_cast<unsigned char*>(buffer.data()),
                                   GL_UNSIGNED_BYTE, 64, 64)) {
      throw Error("OSMesaMakeCurrent failed for the renderer's OpenGL context");
    }
  }
};

Eigen::Matrix<double, 7, 1> RgbdFrame::camera_pose() const {
  const Eigen::Quaterniond q(camera_rotation);
  Eigen::Matrix<double, 7, 1> pose;
  pose << camera_position, q.w(), q.x(), q.y(), q.z();
  return pose;
}

Eigen::Vector3d backproject(const RgbdFrame& frame, double u, double v, double depth) {
  const CameraIntrinsics& k = frame.intrinsics;
  const Eigen::Vector3d p_camera((u - k.cx) / k.fx * depth, -(v - k.cy) / k.fy * depth, -depth);
  return frame.camera_position + frame.camera_rotation * p_camera;
}

PointArray backproject_pixels(const RgbdFrame& frame, const Eigen::Ref<const PixelArray>& uv,
                              const Eigen::Ref<const Eigen::VectorXd>& depth) {
  if (uv.rows() != depth.size()) {
    throw ParameterError("backproject_pixels: uv has " + std::to_string(uv.rows()) +
                         " rows but depth has " + std::to_string(depth.size()) + " values");
  }
  const CameraIntrinsics& k = frame.intrinsics;
  PointArray camera_points(uv.rows(), 3);
  camera_points.col(0) = ((uv.col(0).array() - k.cx) / k.fx * depth.array()).matrix();
  camera_points.col(1) = (-(uv.col(1).array() - k.cy) / k.fy * depth.array()).matrix();
  camera_points.col(2) = -depth;
  PointArray world = camera_points * frame.camera_rotation.transpose();
  world.rowwise() += frame.camera_position.transpose();
  return world;
}

void add_depth_noise(RgbdFrame& frame, double sigma, std::uint64_t seed) {
  require::non_negative("add_depth_noise: sigma", sigma, " m");
  if (sigma == 0.0) return;
  std::mt19937_64 generator(seed);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(sigma));
  for (float& depth : frame.depth) depth += noise(generator);
}

Renderer::Renderer(const mjModel* model, int width, int height)
    : model_(model), width_(width), height_(height) {
  if (!model) throw ParameterError("Renderer: model is null");
  if (width <= 0 || height <= 0) {
    throw ParameterError("Renderer: image size must be positive, got width=" +
                         std::to_string(width) + " height=" + std::to_string(height));
  }
  if (width > model->vis.global.offwidth || height > model->vis.global.offheight) {
    throw ParameterError("Renderer: image size " + std::to_string(width) + "x" +
                         std::to_string(height) + " exceeds the model's offscreen buffer " +
                         std::to_string(model->vis.global.offwidth) + "x" +
                         std::to_string(model->vis.global.offheight) +
                         " (<visual><global offwidth offheight> in the MJCF)");
  }
  claim_gl_platform(GlPlatform::OSMesa);
  const OSMesaApi& api = osmesa_api();
  gl_ = std::make_unique<Gl>();
  gl_->context = api.create_context_ext(OSMESA_RGBA, 24, 8, 8, nullptr);
  if (!gl_->context) throw Error("OSMesaCreateContextExt failed: no offscreen OpenGL context");
  try {
    gl_->make_current();
  } catch (const Error&) {
    api.destroy_context(gl_->context);  // the destructor does not run for a failed constructor
    throw;
  }

  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  mjv_defaultOption(&option_);
  mjv_defaultCamera(&camera_);
  // A depth camera sees geometry only: sites and other decorations are hidden.
  for (int i = 0; i < mjNGROUP; ++i) option_.sitegroup[i] = 0;
  mjv_makeScene(model_, &scene_, 2000);
  mjr_makeContext(model_, &context_, mjFONTSCALE_100);
  if (!context_.offFBO) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    api.destroy_context(gl_->context);
    throw Error("MuJoCo could not create its offscreen framebuffer in the OSMesa context");
  }
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  camera_.type = mjCAMERA_FIXED;
  rgb_bottom_up_.resize(static_cast<size_t>(3) * width_ * height_);
  depth_bottom_up_.resize(static_cast<size_t>(width_) * height_);
}

Renderer::~Renderer() {
  if (gl_ && gl_->context) {
    try {
      gl_->make_current();
    } catch (const Error&) {
      // freeing GL objects needs the context; without it only the host memory is released
    }
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    osmesa_api().destroy_context(gl_->context);
  }
}

std::vector<std::string> Renderer::camera_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < model_->ncam; ++i) {
    const char* name = mj_id2name(model_, mjOBJ_CAMERA, i);
    names.emplace_back(name ? name : "");
  }
  return names;
}

int Renderer::camera_id(const std::string& camera) const {
  const int id = mj_name2id(model_, mjOBJ_CAMERA, camera.c_str());
  if (id < 0) {
    throw ParameterError("unknown camera '" + camera + "'; valid cameras: " +
                         join_camera_names(camera_names()));
  }
  return id;
}

RgbdFrame Renderer::render(const mjData* data, const std::string& camera) {
  RgbdFrame frame;
  render(data, camera, frame);
  return frame;
}

void Renderer::render(const mjData* data, const std::string& camera, RgbdFrame& frame) {
  if (!data) throw ParameterError("Renderer::render: data is null");
  const int id = camera_id(camera);
  gl_->make_current();
  camera_.fixedcamid = id;
  // mjv_updateScene takes a non-const mjData in MuJoCo 2.2 but only reads the kinematics.
  mjv_updateScene(model_, const_cast<mjData*>(data), &option_, nullptr, &camera_, mjCAT_ALL,
                  &scene_);
  const mjrRect viewport = {0, 0, width_, height_};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(rgb_bottom_up_.data(), depth_bottom_up_.data(), viewport, &context_);

  const size_t w = static_cast<size_t>(width_);
  const size_t h = static_cast<size_t>(height_);
  frame.width = width_;
  frame.height = height_;
  frame.rgb.resize(3 * w * h);
  frame.depth.resize(w * h);
  const double extent = model_->stat.extent;
  const double znear = model_->vis.map.znear * extent;
  const double zfar = model_->vis.map.zfar * extent;
  for (size_t row = 0; row < h; ++row) {
    const size_t src = h - 1 - row;  // OpenGL reads the bottom row first
    std::memcpy(&frame.rgb[3 * w * row], &rgb_bottom_up_[3 * w * src], 3 * w);
    const float* z = &depth_bottom_up_[w * src];
    float* out = &frame.depth[w * row];
    for (size_t col = 0; col < w; ++col) {
      // Inverse of the perspective depth mapping (glDepthRange [0, 1]): z_buffer = 0 at znear and 1
      // at zfar, depth = znear * zfar / (zfar - z_buffer * (zfar - znear)).
      out[col] = static_cast<float>(znear * zfar / (zfar - z[col] * (zfar - znear)));
    }
  }
  frame.intrinsics = camera_intrinsics(width_, height_, model_->cam_fovy[id]);
  // MuJoCo's optical axis passes through the continuous image centre (W/2, H/2) measured from the
  // pixel corners; with pixel centres at integer (u, v) that is ((W-1)/2, (H-1)/2).
  frame.intrinsics.cx = 0.5 * (width_ - 1);
  frame.intrinsics.cy = 0.5 * (height_ - 1);
  frame.camera_position = Eigen::Map<const Eigen::Vector3d>(data->cam_xpos + 3 * id);
  // cam_xmat is row-major: its columns are the camera axes in world coordinates.
  frame.camera_rotation =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data->cam_xmat + 9 * id);
  frame.znear = znear;
  frame.zfar = zfar;
}

}  // namespace dlomimic::sim
