#include "dlomimic/sim/scene.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double deg(double d) { return d * kPi / 180.0; }

// Collision bits: robot geoms touch the world and the tube but not each other (the arms are kept
// apart by the controllers, and self-contacts of a torso-mounted pair cost time without
// mattering here); world geoms are all static; tube segments touch the robot and the world but not
// each other (the task never loops the tube; parent-child neighbours are excluded by MuJoCo anyway).
constexpr int kRobotBit = 1, kWorldBit = 2, kTubeBit = 4;

// Robot geometry in the base frame [m] (documented in README "Simulation").
constexpr double kShoulderX = 0.15, kShoulderY = 0.25, kMountZ = 1.76;
// KUKA LWR link lengths: base->shoulder, shoulder->elbow, elbow->wrist, wrist->flange [m].
constexpr double kL0 = 0.31, kL1 = 0.40, kL2 = 0.39, kL3 = 0.078;
// Gripper: housing length, finger pad length/width/thickness, TCP offset from the flange [m].
constexpr double kHousing = 0.09, kPadLength = 0.06, kPadWidth = 0.04, kPadThickness = 0.01;
constexpr double kTcp = kHousing + kPadLength / 2;
// Head camera position (base frame) and the point it looks at [m]. The head sits forward of the
// shoulders (x = 0.30) so that the view cone clears the torso and the arms' mounts.
constexpr double kCamX = 0.30, kCamZ = 1.95, kLookX = 0.60;

struct Xml {
  std::ostringstream s;
  int depth = 0;
  Xml() { s.precision(9); }
  std::ostream& line() {
    for (int i = 0; i < depth; ++i) s << "  ";
    return s;
  }
};

std::string vec(std::initializer_list<double> v) {
  std::ostringstream s;
  s.precision(9);
  bool first = true;
  for (double x : v) {
    if (!first) s << ' ';
    s << x;
    first = false;
  }
  return s.str();
}

std::string rgba(const std::array<double, 3>& c, double a = 1.0) {
  return vec({c[0], c[1], c[2], a});
}

bool finite(double x) { return std::isfinite(x); }

}  // namespace

const std::array<double, 7> kArmJointLimits = {deg(170), deg(120), deg(170), deg(120),
                                               deg(170), deg(120), deg(170)};
const std::array<double, 7> kArmJointVelocityLimits = {deg(110), deg(110), deg(128), deg(128),
                                                       deg(204), deg(184), deg(184)};
const std::array<double, 7> kArmJointTorqueLimits = {176, 176, 100, 100, 100, 38, 38};

std::array<double, 7> home_posture(bool left) {
  // Planar elbow-down posture (q1 = q3 = q5 = q7 = 0): upper arm slightly back, forearm forward,
  // fingers pointing down, TCP about 15 cm above the table at the tube's start line.
  std::array<double, 7> q = {0.0, deg(-5.7), 0.0, deg(-98.0), 0.0, deg(-92.3), 0.0};
  if (!left) {
    // Mirror image through the base xz plane: joints whose axis lies in that plane at q = 0
    // (the z axes of joints 1, 3, 5, 7) change sign, those normal to it (2, 4, 6) do not.
    q[0] = -q[0];
    q[2] = -q[2];
    q[4] = -q[4];
    q[6] = -q[6];
  }
  return q;
}

std::vector<ConstraintPlacement> constraint_layout(const std::string& name) {
  if (name == "offset") return {{0.0, -0.25, 0.0}, {-0.10, 0.25, 0.0}};
  if (name == "inline") return {{0.0, -0.25, 0.0}, {0.0, 0.25, 0.0}};
  std::string valid;
  for (const auto& n : constraint_layout_names()) valid += (valid.empty() ? "'" : ", '") + n + "'";
  throw ParameterError("unknown constraint layout '" + name + "'; valid layouts are " + valid);
}

const std::vector<std::string>& constraint_layout_names() {
  static const std::vector<std::string> names = {"offset", "inline"};
  return names;
}

CameraIntrinsics camera_intrinsics(int width, int height, double fovy_deg) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fovy = fovy_deg;
  k.fy = 0.5 * height / std::tan(0.5 * deg(fovy_deg));
  k.fx = k.fy;
  k.cx = 0.5 * (width - 1);  // pixel centres at integer coordinates (OpenCV), as the renderer uses
  k.cy = 0.5 * (height - 1);
  return k;
}

const std::vector<SceneField>& scene_fields() {
  using P = SceneParams;
  const auto real = [](const char* name, double P::*member, const char* unit, const char* doc) {
    return SceneField{name, member, nullptr, unit, doc};
  };
  const auto integer = [](const char* name, int P::*member, const char* unit, const char* doc) {
    return SceneField{name, nullptr, member, unit, doc};
  };
  static const std::vector<SceneField> fields = {
      real("timestep", &P::timestep, "s", "integration step = control period"),
      real("impratio", &P::impratio, "-", "friction-to-normal impedance ratio (elliptic cones)"),
      integer("solver_iterations", &P::solver_iterations, "-", "Newton solver iterations per step"),
      real("gravity", &P::gravity, "m/s^2", "gravitational acceleration (pointing -z)"),
      real("base_x", &P::base_x, "m", "robot base origin, world x"),
      real("base_y", &P::base_y, "m", "robot base origin, world y"),
      real("base_yaw", &P::base_yaw, "rad", "robot base heading about world z"),
      real("table_height", &P::table_height, "m", "table top above the floor"),
      real("table_length", &P::table_length, "m", "table extent along x"),
      real("table_width", &P::table_width, "m", "table extent along y"),
      real("wall_length", &P::wall_length, "m", "wall length along the tube direction"),
      real("wall_height", &P::wall_height, "m", "wall height above the table"),
      real("wall_gap", &P::wall_gap, "m", "clear distance between the walls of a constraint"),
      real("wall_thickness", &P::wall_thickness, "m", "wall thickness"),
      real("tube_length", &P::tube_length, "m", "tube length"),
      real("tube_radius", &P::tube_radius, "m", "outer radius"),
      real("tube_mass", &P::tube_mass, "kg", "tube mass"),
      integer("tube_segments", &P::tube_segments, "-", "capsule segments (>= 20)"),
      integer("tube_root_segment", &P::tube_root_segment, "-",
              "segment carrying the tube's free joint: -1 = the middle one (default), 0 = the end "
              "at arc length 0 (the tree of the oldest committed recordings)"),
      real("tube_bending_stiffness", &P::tube_bending_stiffness, "N m^2", "EI"),
      real("tube_damping", &P::tube_damping, "N m s/rad", "ball-joint damping"),
      real("tube_friction", &P::tube_friction, "-", "sliding friction of the tube"),
      real("tube_start_x", &P::tube_start_x, "m", "start: tube centre x, testbed frame"),
      real("tube_start_y", &P::tube_start_y, "m", "start: tube centre y, testbed frame"),
      real("marker_width", &P::marker_width, "m", "axial length of a marker ring"),
      real("gripper_stroke", &P::gripper_stroke, "m", "travel of each finger"),
      real("gripper_max_force", &P::gripper_max_force, "N", "maximum gripping force per finger"),
      real("gripper_open_force", &P::gripper_open_force, "N", "opening force"),
      real("finger_friction", &P::finger_friction, "-", "sliding friction of the finger pads"),
      integer("camera_width", &P::camera_width, "px", "image width"),
      integer("camera_height", &P::camera_height, "px", "image height"),
      real("camera_fovy", &P::camera_fovy, "deg", "vertical field of view"),
  };
  return fields;
}

void validate(const SceneParams& p) {
  require::that(finite(p.timestep) && p.timestep > 0 && p.timestep <= 0.01, "SceneParams.timestep", p.timestep,
          "in (0, 0.01] s");
  require::that(finite(p.impratio) && p.impratio >= 1, "SceneParams.impratio", p.impratio, ">= 1");
  require::that(p.solver_iterations >= 1 && p.solver_iterations <= 1000, "SceneParams.solver_iterations",
          p.solver_iterations, "in [1, 1000]");
  require::that(finite(p.gravity) && p.gravity >= 0, "SceneParams.gravity", p.gravity, ">= 0 m/s^2");
  require::that(finite(p.base_x), "SceneParams.base_x", p.base_x, "finite");
  require::that(finite(p.base_y), "SceneParams.base_y", p.base_y, "finite");
  require::that(finite(p.base_yaw), "SceneParams.base_yaw", p.base_yaw, "finite");
  require::that(finite(p.table_height) && p.table_height > 0.1 && p.table_height < 1.5, "SceneParams.table_height",
          p.table_height, "in (0.1, 1.5) m");
  require::that(finite(p.table_length) && p.table_length > 0.1, "SceneParams.table_length", p.table_length, "> 0.1 m");
  require::that(finite(p.table_width) && p.table_width > 0.1, "SceneParams.table_width", p.table_width, "> 0.1 m");
  require::that(finite(p.wall_length) && p.wall_length > 0, "SceneParams.wall_length", p.wall_length, "> 0 m");
  require::that(finite(p.wall_height) && p.wall_height > 0, "SceneParams.wall_height", p.wall_height, "> 0 m");
  require::that(finite(p.wall_gap) && p.wall_gap > 0, "SceneParams.wall_gap", p.wall_gap, "> 0 m");
  require::that(finite(p.wall_thickness) && p.wall_thickness > 0, "SceneParams.wall_thickness", p.wall_thickness,
          "> 0 m");
  for (size_t i = 0; i < p.constraints.size(); ++i) {
    const auto& c = p.constraints[i];
    const std::string f = "SceneParams.constraints[" + std::to_string(i) + "]";
    require::that(finite(c.x) && std::abs(c.x) <= 0.5 * p.table_length, f + ".x", c.x,
            "on the table (|x| <= table_length / 2)");
    require::that(finite(c.y) && std::abs(c.y) <= 0.5 * p.table_width, f + ".y", c.y,
            "on the table (|y| <= table_width / 2)");
    require::that(finite(c.yaw), f + ".yaw", c.yaw, "finite");
  }
  require::that(finite(p.tube_length) && p.tube_length > 0.1 && p.tube_length <= 5, "SceneParams.tube_length",
          p.tube_length, "in (0.1, 5] m");
  require::that(finite(p.tube_radius) && p.tube_radius > 0.001 && p.tube_radius < 0.1, "SceneParams.tube_radius",
          p.tube_radius, "in (0.001, 0.1) m");
  require::that(finite(p.tube_mass) && p.tube_mass > 0, "SceneParams.tube_mass", p.tube_mass, "> 0 kg");
  require::that(p.tube_segments >= 20 && p.tube_segments <= 200, "SceneParams.tube_segments", p.tube_segments,
          "in [20, 200]");
  require::that(p.tube_root_segment >= -1 && p.tube_root_segment < p.tube_segments, "SceneParams.tube_root_segment",
          p.tube_root_segment, "-1 (the middle segment) or in [0, tube_segments)");
  require::that(finite(p.tube_bending_stiffness) && p.tube_bending_stiffness > 0,
          "SceneParams.tube_bending_stiffness", p.tube_bending_stiffness, "> 0 N m^2");
  require::that(finite(p.tube_damping) && p.tube_damping >= 0, "SceneParams.tube_damping", p.tube_damping,
          ">= 0 N m s/rad");
  require::that(finite(p.tube_friction) && p.tube_friction > 0, "SceneParams.tube_friction", p.tube_friction, "> 0");
  require::that(finite(p.tube_start_x) && std::abs(p.tube_start_x) + p.tube_radius <= 0.5 * p.table_length,
          "SceneParams.tube_start_x", p.tube_start_x, "on the table (|x| + radius <= table_length / 2)");
  require::that(finite(p.tube_start_y), "SceneParams.tube_start_y", p.tube_start_y, "finite");
  require::that(finite(p.marker_width) && p.marker_width > 0 && p.marker_width < p.tube_length,
          "SceneParams.marker_width", p.marker_width, "in (0, tube_length) m");
  for (size_t i = 0; i < p.markers.size(); ++i) {
    const auto& mk = p.markers[i];
    const std::string f = "SceneParams.markers[" + std::to_string(i) + "]";
    require::that(finite(mk.arc_length) && mk.arc_length - 0.5 * p.marker_width >= 0 &&
                mk.arc_length + 0.5 * p.marker_width <= p.tube_length,
            f + ".arc_length", mk.arc_length,
            "in [marker_width / 2, tube_length - marker_width / 2] m");
    for (int k = 0; k < 3; ++k) {
      require::that(finite(mk.color_a[k]) && mk.color_a[k] >= 0 && mk.color_a[k] <= 1,
              f + ".color_a[" + std::to_string(k) + "]", mk.color_a[k], "in [0, 1]");
      require::that(finite(mk.color_b[k]) && mk.color_b[k] >= 0 && mk.color_b[k] <= 1,
              f + ".color_b[" + std::to_string(k) + "]", mk.color_b[k], "in [0, 1]");
    }
  }
  require::that(finite(p.gripper_stroke) && p.gripper_stroke > p.tube_radius && p.gripper_stroke <= 0.1,
          "SceneParams.gripper_stroke", p.gripper_stroke, "in (tube_radius, 0.1] m (the tube must fit)");
  require::that(finite(p.gripper_max_force) && p.gripper_max_force > 0, "SceneParams.gripper_max_force",
          p.gripper_max_force, "> 0 N");
  require::that(finite(p.gripper_open_force) && p.gripper_open_force > 0 &&
              p.gripper_open_force <= p.gripper_max_force,
          "SceneParams.gripper_open_force", p.gripper_open_force, "in (0, gripper_max_force] N");
  require::that(finite(p.finger_friction) && p.finger_friction > 0, "SceneParams.finger_friction", p.finger_friction,
          "> 0");
  require::that(p.camera_width >= 16 && p.camera_width <= 4096, "SceneParams.camera_width", p.camera_width,
          "in [16, 4096] px");
  require::that(p.camera_height >= 16 && p.camera_height <= 4096, "SceneParams.camera_height", p.camera_height,
          "in [16, 4096] px");
  require::that(finite(p.camera_fovy) && p.camera_fovy > 1 && p.camera_fovy < 170, "SceneParams.camera_fovy",
          p.camera_fovy, "in (1, 170) deg");
}

namespace {

// One arm: mount (static) -> link1..link7 -> gripper (F/T site) -> finger_a, finger_b.
void emit_arm(Xml& x, const std::string& a, double y_sign, const SceneParams& p) {
  const std::string robot = " contype=\"" + std::to_string(kRobotBit) + "\" conaffinity=\"" +
                            std::to_string(kWorldBit | kTubeBit) + "\"";
  // The arm's own z axis points down from the shoulder mount (rotation by pi about x).
  x.line() << "<body name=\"" << a << "/mount\" pos=\"" << vec({kShoulderX, y_sign * kShoulderY, kMountZ})
           << "\" quat=\"0 1 0 0\">\n";
  ++x.depth;
  x.line() << "<geom name=\"" << a << "/mount\" type=\"cylinder\" size=\"0.07 0.02\" pos=\"0 0 -0.02\""
           << robot << " rgba=\"0.3 0.3 0.3 1\"/>\n";
  struct Link {
    double offset;  // body position along the parent's z [m]
    const char* axis;
    double length;  // capsule along z [m]
    double radius;  // [m]
    double mass;    // [kg]
  };
  // KUKA LWR 4: masses ~16 kg in total; joints 1..7 with alternating z/y axes (S-R-S).
  const Link links[7] = {{0.0, "0 0 1", kL0, 0.065, 2.7},      {kL0, "0 1 0", 0.20, 0.06, 2.7},
                         {0.20, "0 0 1", 0.20, 0.06, 2.5},     {0.20, "0 -1 0", 0.19, 0.055, 2.5},
                         {0.19, "0 0 1", 0.20, 0.05, 1.7},     {0.20, "0 1 0", 0.0, 0.05, 1.6},
                         {0.0, "0 0 1", kL3, 0.04, 0.3}};
  for (int i = 0; i < 7; ++i) {
    const Link& l = links[i];
    const std::string n = a + "/link" + std::to_string(i + 1);
    x.line() << "<body name=\"" << n << "\" pos=\"0 0 " << l.offset << "\">\n";
    ++x.depth;
    x.line() << "<joint name=\"" << a << "/joint" << i + 1 << "\" class=\"arm" << i + 1
             << "\" axis=\"" << l.axis << "\"/>\n";
    if (l.length > 0) {
      x.line() << "<geom name=\"" << n << "\" type=\"capsule\" fromto=\"0 0 0 0 0 " << l.length
               << "\" size=\"" << l.radius << "\" mass=\"" << l.mass << "\"" << robot
               << " rgba=\"0.9 0.5 0.1 1\"/>\n";
    } else {
      x.line() << "<geom name=\"" << n << "\" type=\"sphere\" size=\"" << l.radius << "\" mass=\""
               << l.mass << "\"" << robot << " rgba=\"0.9 0.5 0.1 1\"/>\n";
    }
  }
  // Gripper (PG70-like) on the flange: its own body, so the wrist force sensor measures the
  // interaction between link7 and everything beyond the flange.
  x.line() << "<body name=\"" << a << "/gripper\" pos=\"0 0 " << kL3 << "\">\n";
  ++x.depth;
  x.line() << "<site name=\"" << a << "/ft\" size=\"0.01\" rgba=\"0 0 1 0.5\"/>\n";
  x.line() << "<site name=\"" << a << "/ee\" pos=\"0 0 " << kTcp << "\" size=\"0.008\" rgba=\"1 0 0 0.5\"/>\n";
  x.line() << "<geom name=\"" << a << "/housing\" type=\"box\" size=\"0.045 0.05 " << kHousing / 2
           << "\" pos=\"0 0 " << kHousing / 2 << "\" mass=\"1.2\"" << robot
           << " rgba=\"0.6 0.6 0.65 1\"/>\n";
  for (int f = 0; f < 2; ++f) {
    const double s = f == 0 ? 1.0 : -1.0;  // finger a closes from +y, finger b from -y
    const std::string fn = a + (f == 0 ? "/finger_a" : "/finger_b");
    x.line() << "<body name=\"" << fn << "\" pos=\"0 0 " << kHousing << "\">\n";
    ++x.depth;
    x.line() << "<joint name=\"" << fn << "\" class=\"finger\" axis=\"0 " << s << " 0\" range=\"0 "
             << p.gripper_stroke << "\"/>\n";
    // The pad's inner face is at y = +-q (q = finger joint position): opening = q_a + q_b.
    x.line() << "<geom name=\"" << fn << "\" type=\"box\" class=\"pad\" size=\"" << kPadWidth / 2
             << " " << kPadThickness / 2 << " " << kPadLength / 2 << "\" pos=\"0 "
             << s * kPadThickness / 2 << " " << kPadLength / 2 << "\"" << robot << "/>\n";
    --x.depth;
    x.line() << "</body>\n";
  }
  --x.depth;
  x.line() << "</body>\n";
  for (int i = 0; i < 7; ++i) {
    --x.depth;
    x.line() << "</body>\n";
  }
  --x.depth;
  x.line() << "</body>\n";
}

}  // namespace

int tube_root(const SceneParams& p) {
  return p.tube_root_segment >= 0 ? p.tube_root_segment : p.tube_segments / 2;
}

std::string generate_mjcf(const SceneParams& p) {
  validate(p);
  Xml x;
  const int n = p.tube_segments;
  const double seg = p.tube_length / n;
  const double seg_mass = p.tube_mass / n;
  // Discrete elastic rod: a ball joint every segment length l carries the bending moment
  // M = EI kappa = EI theta / l, i.e. a rotational spring k = EI / l. The ball joint's spring is
  // isotropic, so torsion gets the same stiffness (silicone: GJ = EI / (1 + nu) ~ 0.67 EI; the
  // tube's torsion is not excited by this task, so the simpler model is kept).
  const double joint_stiffness = p.tube_bending_stiffness / seg;

  x.s << "<mujoco model=\"dlomimic_tube_mounting\">\n";
  x.depth = 1;
  x.line() << "<compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"true\"/>\n";
  // Elliptic cones with impratio ~10 let a friction grasp hold the 1.25 kg tube without creeping;
  // Newton converges in 1-3 iterations, so 30 is a cap rather than a cost. Jacobians: measured on
  // an execution's contact states (grasp, lift, the tube pressed onto and slid over a wall top;
  // docs/performance.md), sparse is ~11% faster than dense for the middle-rooted tube, whose
  // contact rows span half the DoFs, while for the end-rooted tree (tube_root_segment = 0) dense
  // is faster (sparse +30%): each tree gets its faster one.
  x.line() << "<option timestep=\"" << p.timestep << "\" gravity=\"0 0 " << -p.gravity
           << "\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"" << p.impratio
           << "\" solver=\"Newton\" iterations=\"" << p.solver_iterations
           << "\" tolerance=\"1e-8\" jacobian=\"" << (tube_root(p) == 0 ? "dense" : "sparse") << "\"/>\n";
  x.line() << "<size nconmax=\"300\" njmax=\"1500\" nstack=\"1000000\" nkey=\"1\"/>\n";
  x.line() << "<visual><global offwidth=\"" << p.camera_width << "\" offheight=\"" << p.camera_height
           << "\"/><quality shadowsize=\"2048\" offsamples=\"0\"/></visual>\n";  // no MSAA: a depth camera has none, and it halves the frame time
  x.line() << "<default>\n";
  ++x.depth;
  for (int i = 0; i < 7; ++i) {
    // LWR joints: limits, and heavy reflected rotor inertia (gear ratio ~160) as armature.
    static const double damping[7] = {60, 60, 30, 30, 10, 6, 4};
    static const double armature[7] = {0.4, 0.4, 0.25, 0.25, 0.1, 0.05, 0.05};
    x.line() << "<default class=\"arm" << i + 1 << "\"><joint range=\"" << -kArmJointLimits[i] << " "
             << kArmJointLimits[i] << "\" damping=\"" << damping[i] << "\" armature=\"" << armature[i]
             << "\"/></default>\n";
  }
  x.line() << "<default class=\"finger\"><joint type=\"slide\" damping=\"150\" armature=\"0.05\" solreflimit=\"0.004 1\"/></default>\n";
  x.line() << "<default class=\"pad\"><geom mass=\"0.1\" condim=\"4\" friction=\"" << p.finger_friction
           << " 0.01 0.0001\" solref=\"0.004 1\" solimp=\"0.95 0.99 0.001\" rgba=\"0.15 0.15 0.15 1\"/></default>\n";
  x.line() << "<default class=\"tube\"><joint type=\"ball\" stiffness=\"" << joint_stiffness
           << "\" damping=\"" << p.tube_damping << "\" armature=\"0.0001\"/>"
           << "<geom type=\"capsule\" size=\"" << p.tube_radius << "\" mass=\"" << seg_mass
           << "\" friction=\"" << p.tube_friction << " 0.005 0.0001\" solref=\"0.004 1\" solimp=\"0.95 0.99 0.001\" contype=\"" << kTubeBit
           << "\" conaffinity=\"" << (kRobotBit | kWorldBit) << "\" rgba=\"0.85 0.85 0.8 1\"/></default>\n";
  x.line() << "<default class=\"world\"><geom contype=\"" << kWorldBit << "\" conaffinity=\""
           << (kRobotBit | kTubeBit) << "\" friction=\"0.6 0.005 0.0001\"/></default>\n";
  --x.depth;
  x.line() << "</default>\n";

  x.line() << "<asset>\n";
  x.line() << "  <texture name=\"floor\" type=\"2d\" builtin=\"checker\" rgb1=\"0.4 0.4 0.42\" rgb2=\"0.5 0.5 0.52\" width=\"256\" height=\"256\"/>\n";
  x.line() << "  <material name=\"floor\" texture=\"floor\" texrepeat=\"6 6\"/>\n";
  x.line() << "</asset>\n";

  x.line() << "<worldbody>\n";
  ++x.depth;
  x.line() << "<light name=\"sun\" pos=\"0 0 3.5\" dir=\"0 0 -1\" directional=\"true\" diffuse=\"0.7 0.7 0.7\"/>\n";
  x.line() << "<light name=\"fill\" pos=\"-1 1 2.5\" dir=\"0.3 -0.3 -1\" diffuse=\"0.3 0.3 0.3\"/>\n";
  x.line() << "<geom name=\"floor\" type=\"plane\" size=\"4 4 0.1\" class=\"world\" material=\"floor\"/>\n";
  {
    // The overview camera (dlomimic render --camera free): fixed in the world, beyond the
    // table's far right corner and above it, looking back at the table and the robot, so that
    // both wall pairs, the whole tube and both hands are in view. A camera has no physics: the
    // simulation is the same with or without it.
    const Eigen::Vector3d eye(1.05, -1.25, p.table_height + 1.05);
    const Eigen::Vector3d target(-0.25, 0.0, p.table_height + 0.05);
    const Eigen::Vector3d forward = (target - eye).normalized();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d up = right.cross(forward);
    x.line() << "<camera name=\"overview\" pos=\"" << vec({eye.x(), eye.y(), eye.z()}) << "\" xyaxes=\""
             << vec({right.x(), right.y(), right.z(), up.x(), up.y(), up.z()}) << "\" fovy=\"50\"/>\n";
  }

  // ---- robot: base platform, torso, head camera, two arms
  x.line() << "<body name=\"base\" pos=\"" << vec({p.base_x, p.base_y, 0.0}) << "\" euler=\"0 0 "
           << p.base_yaw << "\">\n";
  ++x.depth;
  const std::string robot_static = " contype=\"" + std::to_string(kRobotBit) + "\" conaffinity=\"" +
                                   std::to_string(kWorldBit | kTubeBit) + "\"";
  x.line() << "<geom name=\"base/platform\" type=\"box\" size=\"0.3 0.3 0.15\" pos=\"0 0 0.15\""
           << robot_static << " rgba=\"0.25 0.25 0.3 1\"/>\n";
  x.line() << "<geom name=\"base/torso\" type=\"box\" size=\"0.12 0.17 0.72\" pos=\"0 0 1.02\""
           << robot_static << " rgba=\"0.7 0.7 0.72 1\"/>\n";
  x.line() << "<geom name=\"base/shoulders\" type=\"box\" size=\"0.09 0.32 0.03\" pos=\""
           << vec({kShoulderX - 0.03, 0.0, kMountZ + 0.03}) << "\"" << robot_static
           << " rgba=\"0.7 0.7 0.72 1\"/>\n";
  x.line() << "<geom name=\"base/head\" type=\"box\" size=\"0.05 0.12 0.04\" pos=\""
           << vec({kCamX - 0.06, 0.0, kCamZ}) << "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.2 0.2 0.2 1\"/>\n";
  {
    // Camera looks along its -z at (kLookX, 0, table top); image x = robot -y (right), y up.
    const double dx = kLookX - kCamX, dz = p.table_height - kCamZ;
    const double norm = std::hypot(dx, dz);
    const double zx = -dx / norm, zz = -dz / norm;  // camera z axis (backwards)
    // y = z x x with x = (0, -1, 0): y = (zz, 0, -zx)... (z x x) = (zy*xz - zz*xy, zz*xx - zx*xz, zx*xy - zy*xx)
    const double yx = zz, yz = -zx;
    x.line() << "<camera name=\"head\" pos=\"" << vec({kCamX, 0.0, kCamZ}) << "\" xyaxes=\""
             << vec({0.0, -1.0, 0.0, yx, 0.0, yz}) << "\" fovy=\"" << p.camera_fovy << "\"/>\n";
  }
  emit_arm(x, "left", 1.0, p);
  emit_arm(x, "right", -1.0, p);
  --x.depth;
  x.line() << "</body>\n";

  // ---- tube: straight along +y on the table, arc length 0 at the -y end. Every segment body has
  // its frame at its start (arc length i l) with x along the tube, whatever the tree: the root
  // segment carries the free joint, the segments beyond it hang off it forwards (the ball joint of
  // node i, between segments i-1 and i, on body i at its origin), those before it backwards (the
  // ball joint of node i+1 on body i at its end, (l, 0, 0)).
  const double z0 = p.table_height + p.tube_radius;
  const int root = tube_root(p);
  const auto emit_segment_geoms = [&](int i) {
    x.line() << "<geom name=\"tube/seg" << i << "\" fromto=\"0 0 0 " << seg << " 0 0\"/>\n";
    // Marker halves whose centre falls on this segment (visual only).
    for (size_t k = 0; k < p.markers.size(); ++k) {
      const auto& mk = p.markers[k];
      for (int h = 0; h < 2; ++h) {
        const double centre = mk.arc_length + (h == 0 ? -0.25 : 0.25) * p.marker_width;
        const int owner = std::min(n - 1, static_cast<int>(centre / seg));
        if (owner != i) continue;
        x.line() << "<geom name=\"tube/marker" << k << (h == 0 ? "_a" : "_b")
                 << "\" type=\"cylinder\" size=\"" << p.tube_radius + 0.002 << " "
                 << 0.25 * p.marker_width << "\" pos=\"" << centre - i * seg
                 << " 0 0\" quat=\"0.70710678118654757 0 0.70710678118654757 0\" mass=\"0\" contype=\"0\" conaffinity=\"0\" rgba=\""
                 << rgba(h == 0 ? mk.color_a : mk.color_b) << "\"/>\n";
      }
    }
  };
  x.line() << "<body name=\"tube/seg" << root << "\" pos=\""
           << vec({p.tube_start_x, p.tube_start_y - 0.5 * p.tube_length + root * seg, z0})
           << "\" quat=\"0.70710678118654757 0 0 0.70710678118654757\" childclass=\"tube\">\n";
  ++x.depth;
  x.line() << "<freejoint name=\"tube/root\"/>\n";
  emit_segment_geoms(root);
  for (int i = root + 1; i < n; ++i) {  // forwards
    x.line() << "<body name=\"tube/seg" << i << "\" pos=\"" << seg << " 0 0\">\n";
    ++x.depth;
    x.line() << "<joint name=\"tube/joint" << i << "\"/>\n";
    emit_segment_geoms(i);
  }
  for (int i = root + 1; i < n; ++i) {
    --x.depth;
    x.line() << "</body>\n";
  }
  for (int i = root - 1; i >= 0; --i) {  // backwards
    x.line() << "<body name=\"tube/seg" << i << "\" pos=\"" << -seg << " 0 0\">\n";
    ++x.depth;
    x.line() << "<joint name=\"tube/joint" << i + 1 << "\" pos=\"" << seg << " 0 0\"/>\n";
    emit_segment_geoms(i);
  }
  for (int i = root - 1; i >= 0; --i) {
    --x.depth;
    x.line() << "</body>\n";
  }
  --x.depth;
  x.line() << "</body>\n";

  // ---- testbed: the table (top at the testbed origin) and the wall pairs
  x.line() << "<body name=\"testbed\" pos=\"0 0 " << p.table_height << "\" childclass=\"world\">\n";
  ++x.depth;
  x.line() << "<geom name=\"testbed/table\" type=\"box\" size=\"" << 0.5 * p.table_length << " "
           << 0.5 * p.table_width << " 0.02\" pos=\"0 0 -0.02\" rgba=\"0.55 0.4 0.25 1\"/>\n";
  for (int sx = -1; sx <= 1; sx += 2) {
    for (int sy = -1; sy <= 1; sy += 2) {
      x.line() << "<geom name=\"testbed/leg" << (sx + 1) + (sy + 1) / 2 << "\" type=\"box\" size=\"0.025 0.025 "
               << 0.5 * (p.table_height - 0.04) << "\" pos=\""
               << vec({sx * (0.5 * p.table_length - 0.05), sy * (0.5 * p.table_width - 0.05),
                       -0.04 - 0.5 * (p.table_height - 0.04)})
               << "\" contype=\"0\" conaffinity=\"0\" rgba=\"0.45 0.3 0.2 1\"/>\n";
    }
  }
  for (size_t i = 0; i < p.constraints.size(); ++i) {
    const auto& c = p.constraints[i];
    const std::string cn = "testbed/c" + std::to_string(i + 1);
    x.line() << "<body name=\"" << cn << "\" pos=\"" << vec({c.x, c.y, 0.0}) << "\" euler=\"0 0 "
             << c.yaw << "\">\n";
    // Walls run along the local y axis; wall a on the -x side, wall b on the +x side.
    const double off = 0.5 * p.wall_gap + 0.5 * p.wall_thickness;
    for (int w = 0; w < 2; ++w) {
      x.line() << "  <geom name=\"" << cn << (w == 0 ? "_wall_a" : "_wall_b") << "\" type=\"box\" size=\""
               << vec({0.5 * p.wall_thickness, 0.5 * p.wall_length, 0.5 * p.wall_height}) << "\" pos=\""
               << vec({w == 0 ? -off : off, 0.0, 0.5 * p.wall_height}) << "\" rgba=\"0.6 0.6 0.6 1\"/>\n";  // neutral: no marker hue
    }
    x.line() << "</body>\n";
  }
  --x.depth;
  x.line() << "</body>\n";
  --x.depth;
  x.line() << "</worldbody>\n";

  // ---- grippers: coupled fingers (PG70: one drive), a force actuator on the opening
  x.line() << "<tendon>\n";
  for (const char* a : {"left", "right"}) {
    x.line() << "  <fixed name=\"" << a << "/gripper_opening\"><joint joint=\"" << a
             << "/finger_a\" coef=\"1\"/><joint joint=\"" << a << "/finger_b\" coef=\"1\"/></fixed>\n";
  }
  x.line() << "</tendon>\n";
  x.line() << "<equality>\n";
  for (const char* a : {"left", "right"}) {
    x.line() << "  <joint name=\"" << a << "/finger_coupling\" joint1=\"" << a << "/finger_b\" joint2=\""
             << a << "/finger_a\" polycoef=\"0 1 0 0 0\"/>\n";
  }
  x.line() << "</equality>\n";

  x.line() << "<actuator>\n";
  // Joint servos: stiff position loops (the LWR's joint controller), torque-limited like the LWR.
  static const double kp[7] = {3000, 3000, 1500, 1500, 600, 300, 200};
  for (const char* a : {"left", "right"}) {
    for (int i = 0; i < 7; ++i) {
      x.line() << "  <position name=\"" << a << "/joint" << i + 1 << "\" joint=\"" << a << "/joint"
               << i + 1 << "\" kp=\"" << kp[i] << "\" ctrlrange=\"" << -kArmJointLimits[i] << " "
               << kArmJointLimits[i] << "\" forcerange=\"" << -kArmJointTorqueLimits[i] << " "
               << kArmJointTorqueLimits[i] << "\"/>\n";
    }
    // ctrl < 0 closes with |ctrl| N per finger, ctrl > 0 opens.
    x.line() << "  <motor name=\"" << a << "/gripper\" tendon=\"" << a
             << "/gripper_opening\" ctrlrange=\"" << -p.gripper_max_force << " " << p.gripper_max_force
             << "\"/>\n";
  }
  x.line() << "</actuator>\n";

  x.line() << "<sensor>\n";
  for (const char* a : {"left", "right"}) {
    x.line() << "  <force name=\"" << a << "/ft_force\" site=\"" << a << "/ft\"/>\n";
    x.line() << "  <torque name=\"" << a << "/ft_torque\" site=\"" << a << "/ft\"/>\n";
  }
  x.line() << "</sensor>\n";

  // ---- keyframe "home": arms at the home posture, grippers open, tube at its start
  {
    std::ostringstream q, ctrl;
    q.precision(17);
    ctrl.precision(17);
    for (bool left : {true, false}) {
      const auto h = home_posture(left);
      for (double v : h) q << v << ' ';
      q << p.gripper_stroke << ' ' << p.gripper_stroke << ' ';
      for (double v : h) ctrl << v << ' ';
      ctrl << p.gripper_open_force << ' ';
    }
    q << p.tube_start_x << ' ' << p.tube_start_y - 0.5 * p.tube_length + root * seg << ' ' << z0
      << " 0.70710678118654757 0 0 0.70710678118654757";
    for (int i = 1; i < n; ++i) q << " 1 0 0 0";
    std::string c = ctrl.str();
    c.pop_back();
    x.line() << "<keyframe><key name=\"home\" qpos=\"" << q.str() << "\" ctrl=\"" << c << "\"/></keyframe>\n";
  }
  x.s << "</mujoco>\n";
  return x.s.str();
}

}  // namespace dlomimic::sim
