#include "dlomimic/sim/viewer.hpp"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cstring>
#include <iomanip>
#include <locale>
#include <sstream>
#include <mutex>
#include <string>

#include "dlomimic/error.hpp"
#include "dlomimic/sim/gl_platform.hpp"

namespace dlomimic::sim {
namespace {

std::mutex glfw_mutex;
int open_viewers = 0;  // glfwInit with the first Viewer, glfwTerminate after the last one
std::string glfw_last_error;

void on_glfw_error(int code, const char* description) {
  glfw_last_error = "GLFW error " + std::to_string(code) + ": " + description;
}

const char* kHelp =
    "mouse: left drag rotate, right drag move, middle drag or wheel zoom\n"
    "Tab    cycle camera (free, then the model's cameras)\n"
    "Space  pause/resume the simulation\n"
    "C      show/hide contact points and forces\n"
    "H      show/hide this help\n"
    "Esc    close the window";

}  // namespace

const char* viewer_controls_help() { return kHelp; }

Viewer::Viewer(const mjModel* model, const mjData* data, const ViewerOptions& options)
    : model_(model), data_(data), max_user_geoms_(options.max_user_geoms) {
  if (!model || !data) throw ParameterError("Viewer: model and data must not be null");
  if (options.width <= 0 || options.height <= 0) {
    throw ParameterError("Viewer: window size must be positive, got width=" +
                         std::to_string(options.width) + " height=" +
                         std::to_string(options.height));
  }
  if (options.max_user_geoms < 0) {
    throw ParameterError("Viewer: max_user_geoms must be >= 0, got " +
                         std::to_string(options.max_user_geoms));
  }
  claim_gl_platform(GlPlatform::Glfw);
  {
    std::lock_guard<std::mutex> lock(glfw_mutex);
    if (open_viewers == 0) {
      glfwSetErrorCallback(on_glfw_error);
      if (!glfwInit()) {
        throw Error("cannot open a viewer window (is DISPLAY set? run under xvfb-run for a "
                    "virtual display): " + glfw_last_error);
      }
    }
    glfwWindowHint(GLFW_SAMPLES, 4);
    glfwWindowHint(GLFW_VISIBLE, GLFW_TRUE);
    window_ = glfwCreateWindow(options.width, options.height, options.title.c_str(), nullptr,
                               nullptr);
    if (!window_) {
      if (open_viewers == 0) glfwTerminate();
      throw Error("cannot create the viewer window: " + glfw_last_error);
    }
    ++open_viewers;
  }
  glfwMakeContextCurrent(window_);
  glfwSwapInterval(0);  // the caller paces the loop (real time); never block on vsync
  glfwSetWindowUserPointer(window_, this);
  glfwSetKeyCallback(window_, on_key);
  glfwSetMouseButtonCallback(window_, on_mouse_button);
  glfwSetCursorPosCallback(window_, on_cursor);
  glfwSetScrollCallback(window_, on_scroll);

  mjv_defaultScene(&scene_);
  mjr_defaultContext(&context_);
  mjv_defaultOption(&option_);
  mjv_defaultPerturb(&perturb_);
  mjv_defaultFreeCamera(model_, &camera_);
  mjv_makeScene(model_, &scene_, 5000 + max_user_geoms_);
  mjr_makeContext(model_, &context_, mjFONTSCALE_150);
  user_geoms_.reserve(static_cast<size_t>(max_user_geoms_));
}

Viewer::~Viewer() { close(); }

void Viewer::close() {
  if (!window_) return;
  glfwMakeContextCurrent(window_);
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
  glfwDestroyWindow(window_);
  window_ = nullptr;
  std::lock_guard<std::mutex> lock(glfw_mutex);
  if (--open_viewers == 0) glfwTerminate();
}

bool Viewer::is_open() const { return window_ && !glfwWindowShouldClose(window_); }

void Viewer::draw(const mjrRect& viewport) {
  mjv_updateScene(model_, const_cast<mjData*>(data_), &option_, &perturb_, &camera_, mjCAT_ALL,
                  &scene_);
  for (const mjvGeom& geom : user_geoms_) {
    if (scene_.ngeom >= scene_.maxgeom) break;
    scene_.geoms[scene_.ngeom++] = geom;
  }
  mjr_render(viewport, &scene_, &context_);
  std::string left = overlay_;
  if (paused_) left = left.empty() ? "PAUSED" : "PAUSED\n" + left;
  if (!left.empty()) mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, left.c_str(), nullptr,
                                 &context_);
  std::ostringstream time;  // the classic locale: a decimal point whatever LC_NUMERIC says
  time.imbue(std::locale::classic());
  time << std::fixed << std::setprecision(3) << "t = " << data_->time << " s"
       << (show_help_ ? "" : "\nH: help");
  mjr_overlay(mjFONT_NORMAL, mjGRID_BOTTOMLEFT, viewport, time.str().c_str(), nullptr, &context_);
  if (show_help_) mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, viewport, kHelp, nullptr, &context_);
}

bool Viewer::render() {
  if (!is_open()) return false;
  glfwMakeContextCurrent(window_);
  mjrRect viewport = {0, 0, 0, 0};
  glfwGetFramebufferSize(window_, &viewport.width, &viewport.height);
  draw(viewport);
  glfwSwapBuffers(window_);
  glfwPollEvents();
  return is_open();
}

std::vector<std::uint8_t> Viewer::read_pixels(int& width, int& height) {
  if (!window_) throw Error("Viewer::read_pixels: the window is closed");
  glfwMakeContextCurrent(window_);
  mjrRect viewport = {0, 0, 0, 0};
  glfwGetFramebufferSize(window_, &viewport.width, &viewport.height);
  draw(viewport);
  width = viewport.width;
  height = viewport.height;
  const size_t row = 3 * static_cast<size_t>(width);
  std::vector<std::uint8_t> bottom_up(row * height);
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &context_);
  std::vector<std::uint8_t> top_down(bottom_up.size());
  for (int r = 0; r < height; ++r) {
    std::memcpy(&top_down[row * r], &bottom_up[row * (height - 1 - r)], row);
  }
  return top_down;
}

std::vector<KeyEvent> Viewer::poll_keys() {
  std::vector<KeyEvent> out;
  out.swap(keys_);
  return out;
}

bool Viewer::key_down(int key) const {
  return window_ && glfwGetKey(window_, key) == GLFW_PRESS;
}

void Viewer::set_overlay(const std::string& text) { overlay_ = text; }

void Viewer::add_arrow(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double width,
                       const std::array<float, 4>& rgba) {
  if (static_cast<int>(user_geoms_.size()) >= max_user_geoms_) {
    throw ParameterError("Viewer::add_arrow: the extra-geom capacity (max_user_geoms=" +
                         std::to_string(max_user_geoms_) + ") is full; call clear_geoms()");
  }
  if (!(width > 0.0)) {
    throw ParameterError("Viewer::add_arrow: width must be > 0 m, got " + std::to_string(width));
  }
  mjvGeom geom;
  mjv_initGeom(&geom, mjGEOM_ARROW, nullptr, nullptr, nullptr, rgba.data());
  mjv_makeConnector(&geom, mjGEOM_ARROW, width, from.x(), from.y(), from.z(), to.x(), to.y(),
                    to.z());
  geom.category = mjCAT_DECOR;
  user_geoms_.push_back(geom);
}

void Viewer::clear_geoms() { user_geoms_.clear(); }

void Viewer::set_camera(int camera_id) {
  if (camera_id < -1 || camera_id >= model_->ncam) {
    throw ParameterError("Viewer::set_camera: camera id must be -1 (free) or in [0, " +
                         std::to_string(model_->ncam) + "), got " + std::to_string(camera_id));
  }
  if (camera_id == -1) {
    camera_.type = mjCAMERA_FREE;
  } else {
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = camera_id;
  }
}

void Viewer::set_camera(const std::string& name) {
  const int id = mj_name2id(model_, mjOBJ_CAMERA, name.c_str());
  if (id < 0) {
    std::string valid;
    for (int i = 0; i < model_->ncam; ++i) {
      const char* camera = mj_id2name(model_, mjOBJ_CAMERA, i);
      valid += (valid.empty() ? "'" : ", '") + std::string(camera ? camera : "") + "'";
    }
    throw ParameterError("unknown camera '" + name + "'; valid cameras: " +
                         (valid.empty() ? "(the model has no cameras)" : valid));
  }
  set_camera(id);
}

void Viewer::on_key(GLFWwindow* window, int key, int /*scancode*/, int action, int mods) {
  auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  if (action == GLFW_PRESS) {
    switch (key) {
      case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(window, GLFW_TRUE); break;
      case GLFW_KEY_SPACE: self->paused_ = !self->paused_; break;
      case GLFW_KEY_H: self->show_help_ = !self->show_help_; break;
      case GLFW_KEY_C:
        self->option_.flags[mjVIS_CONTACTPOINT] = !self->option_.flags[mjVIS_CONTACTPOINT];
        self->option_.flags[mjVIS_CONTACTFORCE] = self->option_.flags[mjVIS_CONTACTPOINT];
        break;
      case GLFW_KEY_TAB: {
        const int current = self->camera_.type == mjCAMERA_FIXED ? self->camera_.fixedcamid : -1;
        const int next = current + 1 < self->model_->ncam ? current + 1 : -1;
        self->set_camera(next);
        break;
      }
      default: break;
    }
  }
  self->keys_.push_back({key, action, mods});
}

void Viewer::on_mouse_button(GLFWwindow* window, int /*button*/, int /*action*/, int /*mods*/) {
  auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  self->button_left_ = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS;
  self->button_middle_ = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS;
  self->button_right_ = glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS;
  glfwGetCursorPos(window, &self->last_x_, &self->last_y_);
}

void Viewer::on_cursor(GLFWwindow* window, double x, double y) {
  auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  if (!self->button_left_ && !self->button_middle_ && !self->button_right_) return;
  const double dx = x - self->last_x_;
  const double dy = y - self->last_y_;
  self->last_x_ = x;
  self->last_y_ = y;
  int width = 1, height = 1;
  glfwGetWindowSize(window, &width, &height);
  const bool shift = glfwGetKey(window, GLFW_KEY_LEFT_SHIFT) == GLFW_PRESS ||
                     glfwGetKey(window, GLFW_KEY_RIGHT_SHIFT) == GLFW_PRESS;
  int action = mjMOUSE_ZOOM;
  if (self->button_right_) {
    action = shift ? mjMOUSE_MOVE_H : mjMOUSE_MOVE_V;
  } else if (self->button_left_) {
    action = shift ? mjMOUSE_ROTATE_H : mjMOUSE_ROTATE_V;
  }
  // Dragging while a model camera is shown switches back to the free camera.
  if (self->camera_.type == mjCAMERA_FIXED) self->camera_.type = mjCAMERA_FREE;
  mjv_moveCamera(self->model_, action, dx / height, dy / height, &self->scene_, &self->camera_);
}

void Viewer::on_scroll(GLFWwindow* window, double /*dx*/, double dy) {
  auto* self = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
  mjv_moveCamera(self->model_, mjMOUSE_ZOOM, 0.0, -0.05 * dy, &self->scene_, &self->camera_);
}

}  // namespace dlomimic::sim
