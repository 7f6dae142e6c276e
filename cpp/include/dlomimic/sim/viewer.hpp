#pragma once
// An interactive window (GLFW + MuJoCo's mjr_* renderer) showing a model's current state. The
// window does not step the physics: the caller steps its simulation and calls render() once per
// frame, reading the key events of that frame with poll_keys(). Later tools (teleoperation) reuse it
// through the per-frame hooks: overlay text, key events/held keys, extra geoms (arrows).
//
// Built-in controls: left drag rotates, right drag moves, middle drag or scroll wheel zooms, Tab
// cycles the camera (free camera, then the model's cameras), Space toggles `paused()` (the caller
// decides what pausing means), C toggles contact points and forces, H toggles the help overlay,
// Esc closes the window.
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

struct GLFWwindow;

namespace dlomimic::sim {

//! Window set-up.
struct ViewerOptions {
  int width = 1200;                  //!< initial window width [screen px]
  int height = 800;                  //!< initial window height [screen px]
  std::string title = "dlomimic";    //!< window title
  int max_user_geoms = 100;          //!< capacity for extra geoms per frame (arrows) [-]
};

//! One key press/release/repeat of a frame (GLFW key codes, GLFW_PRESS=1, RELEASE=0, REPEAT=2).
struct KeyEvent {
  int key = 0;     //!< GLFW key code (printable keys: upper-case ASCII, e.g. 'W' = 87)
  int action = 0;  //!< 0 released, 1 pressed, 2 repeated
  int mods = 0;    //!< GLFW modifier bits (1 shift, 2 control, 4 alt)
};

class Viewer {
 public:
  //! Opens the window (dlomimic::Error if there is no display or no GL context). `data` must outlive
  //! the Viewer and belong to `model`.
  Viewer(const mjModel* model, const mjData* data, const ViewerOptions& options = {});
  ~Viewer();
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  //! Draws the current state of `data` with the overlay and extra geoms, swaps buffers and
  //! processes window events. Returns false once the window was closed (by Esc or the user).
  bool render();

  //! Whether the window is still open.
  bool is_open() const;

  //! Closes the window (idempotent).
  void close();

  //! The key events since the previous call (in order).
  std::vector<KeyEvent> poll_keys();

  //! Whether a key (GLFW key code) is currently held down.
  bool key_down(int key) const;

  //! Text drawn at the top left of the window from the next frame on ("" clears it).
  void set_overlay(const std::string& text);

  //! Adds an arrow from `from` to `to` (world, m) drawn in the next frames until clear_geoms();
  //! `width` is the shaft radius [m], `rgba` in [0, 1]. ParameterError if the capacity is full.
  void add_arrow(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double width,
                 const std::array<float, 4>& rgba);

  //! Removes the extra geoms.
  void clear_geoms();

  //! Space toggles this flag; the caller stops stepping while it is set.
  bool paused() const { return paused_; }

  //! Renders the current state into the back buffer and reads it: (H, W, 3) top row first, with the
  //! framebuffer size written to width/height [px].
  std::vector<std::uint8_t> read_pixels(int& width, int& height);

  //! Selects the camera: -1 the free camera, otherwise a model camera id.
  void set_camera(int camera_id);
  //! Selects a model camera by name (ParameterError listing the valid names if unknown).
  void set_camera(const std::string& name);

 private:
  static void on_key(GLFWwindow* window, int key, int scancode, int action, int mods);
  static void on_mouse_button(GLFWwindow* window, int button, int action, int mods);
  static void on_cursor(GLFWwindow* window, double x, double y);
  static void on_scroll(GLFWwindow* window, double dx, double dy);
  void draw(const mjrRect& viewport);

  const mjModel* model_;
  const mjData* data_;
  GLFWwindow* window_ = nullptr;
  mjvScene scene_;
  mjrContext context_;
  mjvOption option_;
  mjvCamera camera_;
  mjvPerturb perturb_;
  std::vector<mjvGeom> user_geoms_;
  int max_user_geoms_;
  std::vector<KeyEvent> keys_;
  std::string overlay_;
  bool show_help_ = false;
  bool paused_ = false;
  bool button_left_ = false;
  bool button_middle_ = false;
  bool button_right_ = false;
  double last_x_ = 0.0;
  double last_y_ = 0.0;
};

//! The help text of the built-in controls (also printed by `dlomimic view --help`).
const char* viewer_controls_help();

}  // namespace dlomimic::sim
