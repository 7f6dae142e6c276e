#pragma once
// Headless offscreen RGB-D rendering of a MuJoCo model through an OSMesa (software) OpenGL context.
//
// Camera convention (MuJoCo's): the camera frame has x to the right of the image, y up, and the
// camera looks along its -z axis. Image convention (OpenCV's): pixel (u, v) is column u (left to
// right) and row v (top to bottom) of the returned arrays, the centre of pixel (u, v) is at the
// continuous coordinate (u, v), so the principal point of a centred camera is ((W-1)/2, (H-1)/2).
// Depth is the distance along the optical axis (-z of the camera) in metres, not the ray length,
// so a pixel back-projects as
//   p_camera = ((u - cx) / fx * depth, -(v - cy) / fy * depth, -depth)
//   p_world  = camera_position + camera_rotation * p_camera.
//
// GL loading: MuJoCo 2.2 resolves GL functions (mjGladLoadGL) through the first GetProcAddress it
// finds among the process's global symbols, in the order EGL, OSMesa, GLX. libOSMesa is therefore
// not linked but opened at run time (dlopen RTLD_GLOBAL) by the first Renderer: a process that only
// opens a GLFW window (the viewer) then resolves through GLX, and a rendering process finds OSMesa
// before the GLX that other modules may load (Debian's cv2 links libGL). A process uses ONE GL
// platform: offscreen Renderers or a Viewer window; mixing both raises dlomimic::Error
// (gl_platform.hpp). A module that loads libEGL globally would break offscreen rendering.
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dlomimic/sim/scene.hpp"  // CameraIntrinsics, camera_intrinsics()

namespace dlomimic::sim {

//! One rendered RGB-D frame with the camera that saw it.
struct RgbdFrame {
  int width = 0;                      //!< image width W [px]
  int height = 0;                     //!< image height H [px]
  std::vector<std::uint8_t> rgb;      //!< (H, W, 3) row-major, top row first, [0, 255]
  std::vector<float> depth;           //!< (H, W) row-major, top row first, optical-axis depth [m];
                                      //!< pixels that hit no geometry read the far plane distance
  CameraIntrinsics intrinsics;        //!< pinhole model of the image
  Eigen::Vector3d camera_position = Eigen::Vector3d::Zero();      //!< camera origin in world [m]
  Eigen::Matrix3d camera_rotation = Eigen::Matrix3d::Identity();  //!< world_R_camera: columns are
                                                                  //!< the camera x (right), y (up),
                                                                  //!< z (backwards) axes in world
  double znear = 0.0;                 //!< near clipping plane [m]
  double zfar = 0.0;                  //!< far clipping plane [m]

  //! Camera pose in the world frame, [x y z qw qx qy qz] (m, unit quaternion of camera_rotation).
  Eigen::Matrix<double, 7, 1> camera_pose() const;
};

//! World point seen at pixel (u, v) [px] with optical-axis depth [m] in the frame's camera.
Eigen::Vector3d backproject(const RgbdFrame& frame, double u, double v, double depth);

//! Row-major (N, 2) pixel coordinates [u v] and (N, 3) points.
using PixelArray = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
using PointArray = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

//! World points (N, 3) [m] of the pixels uv (N, 2) [px] with optical-axis depths (N,) [m].
//! Throws ParameterError if the sizes differ.
PointArray backproject_pixels(const RgbdFrame& frame, const Eigen::Ref<const PixelArray>& uv,
                              const Eigen::Ref<const Eigen::VectorXd>& depth);

//! Adds zero-mean Gaussian noise of standard deviation sigma [m] to every depth pixel, drawn from a
//! generator seeded with `seed` (the same seed gives the same noise). ParameterError if sigma < 0.
void add_depth_noise(RgbdFrame& frame, double sigma, std::uint64_t seed);

//! Offscreen renderer: owns one OSMesa GL context, one mjvScene and one mjrContext (RAII). Several
//! Renderers may exist (each render() makes its own context current); not thread-safe per object.
class Renderer {
 public:
  //! Throws ParameterError if width/height are not positive or exceed the model's offscreen buffer
  //! (<visual><global offwidth offheight>), dlomimic::Error if no OSMesa context can be created.
  Renderer(const mjModel* model, int width = 640, int height = 480);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  //! Renders the named camera (ParameterError listing the valid names if unknown). `data` must hold
  //! up-to-date kinematics (after mj_forward or mj_step) of the model given at construction.
  RgbdFrame render(const mjData* data, const std::string& camera);

  //! Same, into an existing frame (reuses its buffers: no allocation after the first call).
  void render(const mjData* data, const std::string& camera, RgbdFrame& frame);

  //! The names of the model's cameras, in id order.
  std::vector<std::string> camera_names() const;

  const mjModel* model() const { return model_; }  //!< the model given at construction
  int width() const { return width_; }    //!< image width [px]
  int height() const { return height_; }  //!< image height [px]

 private:
  struct Gl;  // the OSMesa context and its colour buffer
  int camera_id(const std::string& camera) const;

  const mjModel* model_;
  int width_;
  int height_;
  std::unique_ptr<Gl> gl_;
  mjvScene scene_;
  mjrContext context_;
  mjvOption option_;
  mjvCamera camera_;
  std::vector<std::uint8_t> rgb_bottom_up_;  // (H, W, 3) as OpenGL reads it, bottom row first
  std::vector<float> depth_bottom_up_;       // (H, W) raw depth buffer in [0, 1]
};

}  // namespace dlomimic::sim
