#pragma once
// The paper's tube-mounting testbed (Rambow et al. 2012, Sec. IV-A/B) as MJCF text generated from a
// parameter set: a bimanual robot (base, torso, two 7-DoF S-R-S KUKA-LWR-like arms, JR3-like wrist
// F/T sensors, PG70-like parallel grippers, a Kinect-like head camera), a silicone tube modelled as a
// chain of capsules with ball joints, and a table with two wall-pair constraints.
//
// Frames: the world frame has its origin on the floor below the table centre, z up. The testbed
// frame is the world frame moved up to the table-top centre (x towards the far side of the table,
// y to the robot's left). The robot base frame (body `base`) sits on the floor at
// (base_x, base_y) with yaw base_yaw; the robot faces its +x axis. Names follow docs/scene_names.md
// (left/joint1..7, left/ee, left/ft, tube/seg0.., testbed/c1_wall_a, ...).
#include <array>
#include <string>
#include <vector>

namespace dlomimic::sim {

//! A two-coloured ring marker on the tube (the paper's grasp markers, Fig. 4).
struct TubeMarker {
  double arc_length = 0.0;                          //!< centre of the ring along the tube [m]
  std::array<double, 3> color_a = {1.0, 0.0, 0.0};  //!< RGB of the half towards arc length 0 [0..1]
  std::array<double, 3> color_b = {0.0, 1.0, 0.0};  //!< RGB of the other half [0..1]
};

//! Placement of one constraint (two parallel walls) on the table, in the testbed frame.
struct ConstraintPlacement {
  double x = 0.0;    //!< gap centre, testbed frame x [m]
  double y = 0.0;    //!< gap centre, testbed frame y [m]
  double yaw = 0.0;  //!< rotation about z; 0 = walls run along the testbed y axis [rad]
};

//! The named placements of the constraints c1, c2 (docs/simulation.md, "Testbed layout"):
//! - "offset" (the default): c1 at (0, -0.25), c2 at (-0.10, +0.25), both with walls
//!   along y. c2 stands 0.10 m (twice the gap) towards the robot from c1's line, so a tube laid
//!   straight through c1 passes beside c2, and the final configuration bends the tube (an S-bend
//!   of 0.10 m over the 0.5 m between the gaps): each constraint needs its own insertion.
//! - "inline": c1 at (0, -0.25), c2 at (0, +0.25): one straight line, so the
//!   first insertion threads both. Recordings store their constraints, so they replay on theirs.
//! Throws ParameterError naming the valid names for any other name.
std::vector<ConstraintPlacement> constraint_layout(const std::string& name);
//! The names constraint_layout() accepts, the default first.
const std::vector<std::string>& constraint_layout_names();

//! Every number that defines the scene. Defaults = the paper's setup (Sec. IV-A/B) where the paper
//! gives a value, and documented choices (README "Simulation") where it does not.
struct SceneParams {
  // ---- physics
  double timestep = 0.001;       //!< integration step = control period (1 kHz) [s]
  double impratio = 10.0;        //!< friction-to-normal impedance ratio (elliptic cones) [-]
  int solver_iterations = 30;    //!< Newton solver iterations per step [-]
  double gravity = 9.81;         //!< gravitational acceleration (pointing -z) [m/s^2]

  // ---- robot base pose in the world (fixed during a task; the uncertainty moves it)
  double base_x = -0.70;         //!< base origin, world x [m]
  double base_y = 0.0;           //!< base origin, world y [m]
  double base_yaw = 0.0;         //!< base heading about world z [rad]

  // ---- testbed (the table top centre is the testbed frame origin)
  double table_height = 0.72;    //!< height of the table top above the floor [m]
  double table_length = 0.70;    //!< table extent along x (depth, away from the robot) [m]
  double table_width = 1.60;     //!< table extent along y [m]
  double wall_length = 0.12;     //!< length of each wall along the tube direction (paper) [m]
  double wall_height = 0.10;     //!< height of each wall above the table top (paper) [m]
  double wall_gap = 0.05;        //!< clear distance between the two walls of a constraint (paper) [m]
  double wall_thickness = 0.02;  //!< thickness of each wall [m]
  std::vector<ConstraintPlacement> constraints = constraint_layout("offset");
  //!< the constraints c1, c2 (testbed frame); the final configuration threads the tube through both

  // ---- tube (the DLO): silicone tube, paper Sec. IV-B
  double tube_length = 1.25;     //!< [m] (paper)
  double tube_radius = 0.02;     //!< outer radius [m] (paper)
  double tube_mass = 1.25;       //!< [kg] (paper)
  int tube_segments = 25;        //!< capsule segments (>= 20) [-]
  //! The segment that carries the tube's free joint, the root of its kinematic tree; the other
  //! segments hang off it in two chains of ball joints [-]. -1 (default) = the middle segment
  //! (tube_segments / 2), 0 = the end at arc length 0 (the oldest committed recordings). The same
  //! bodies, joints, springs and contacts either way (the physics is the same; docs/performance.md
  //! shows the equivalence), but a contact on segment i spans the DoFs from the root to i, so the
  //! middle root halves the constraint Jacobian's fill and the mass matrix's.
  int tube_root_segment = -1;
  double tube_bending_stiffness = 0.25;  //!< EI [N m^2]; silicone E ~ 2.2 MPa (corrugated wall),
                                         //!< hollow section R = 20 mm, r = 11.6 mm (1 kg/m at
                                         //!< 1200 kg/m^3) -> I = 1.11e-7 m^4 (README "Simulation")
  double tube_damping = 0.02;    //!< per ball-joint rotational damping [N m s/rad]
  double tube_friction = 0.8;    //!< sliding friction coefficient of silicone [-]
  double tube_start_x = -0.20;   //!< start configuration: tube straight along +y, centre x, testbed [m]
  double tube_start_y = 0.0;     //!< start configuration: centre y, testbed frame [m]
  std::vector<TubeMarker> markers = {
      {0.25, {1.0, 0.1, 0.1}, {0.1, 0.8, 0.1}},
      {0.625, {0.1, 0.2, 1.0}, {1.0, 0.9, 0.1}},
      {1.00, {0.9, 0.1, 0.9}, {0.1, 0.9, 0.9}}};
  //!< ring markers where the demonstrator grasped (at the sides of and between the constraints)
  double marker_width = 0.03;    //!< axial length of one ring marker (both halves) [m]

  // ---- grippers (Schunk PG70-like)
  double gripper_stroke = 0.035;     //!< travel of each finger [m]; max opening = 2 x stroke
  double gripper_max_force = 200.0;  //!< maximum gripping force per finger [N]
  double gripper_open_force = 30.0;  //!< force used to open [N]
  double finger_friction = 1.2;      //!< sliding friction of the rubber finger pads [-]

  // ---- head camera (Microsoft Kinect-like RGB-D)
  int camera_width = 640;        //!< image width [px]
  int camera_height = 480;       //!< image height [px]
  double camera_fovy = 43.0;     //!< vertical field of view [deg]
};

//! One scalar field of SceneParams: the table that the binding's keywords, to_dict/from_dict and
//! the generated docs (docs/scene_params.md) are built from, so a field is declared once more here
//! and nowhere else. Exactly one of the member pointers is set.
struct SceneField {
  const char* name;                  //!< keyword and JSON key (the member's name)
  double SceneParams::*real;         //!< a double member, or nullptr
  int SceneParams::*integer;         //!< an int member, or nullptr
  const char* unit;                  //!< unit of the value ("-" for a pure number)
  const char* doc;                   //!< one line, what the value means
};

//! The scalar fields in declaration order (the lists `constraints` and `markers` are not scalars:
//! they are bound and serialised as lists of ConstraintPlacement / TubeMarker).
const std::vector<SceneField>& scene_fields();

//! Throws ParameterError naming the first invalid field and its value.
void validate(const SceneParams& params);

//! The root segment of the tube's tree: tube_root_segment, or tube_segments / 2 for -1.
int tube_root(const SceneParams& params);

//! The MJCF text of the scene (validated first).
std::string generate_mjcf(const SceneParams& params);

//! Joint limits of the KUKA LWR (+-170/120/170/120/170/120/170 deg) [rad].
extern const std::array<double, 7> kArmJointLimits;
//! Joint velocity limits of the KUKA LWR 4 (110/110/128/128/204/184/184 deg/s) [rad/s].
extern const std::array<double, 7> kArmJointVelocityLimits;
//! Joint torque limits of the KUKA LWR 4 (176/176/100/100/100/38/38 Nm) [Nm].
extern const std::array<double, 7> kArmJointTorqueLimits;
//! The home posture of the left arm (hand above the table, fingers pointing down) [rad]; the right
//! arm mirrors it (see home_posture()).
std::array<double, 7> home_posture(bool left);

//! Facts derived from the parameters that tools and reports print (`dlomimic scene --json`).
struct CameraIntrinsics {
  int width = 0;      //!< [px]
  int height = 0;     //!< [px]
  double fx = 0.0;    //!< focal length along x [px]
  double fy = 0.0;    //!< focal length along y [px]
  double cx = 0.0;    //!< principal point x [px]
  double cy = 0.0;    //!< principal point y [px]
  double fovy = 0.0;  //!< vertical field of view [deg]
};

//! Pinhole intrinsics of a MuJoCo camera with vertical field of view fovy: square pixels,
//! fy = fx = 0.5 height / tan(fovy / 2), principal point cx = (width - 1) / 2, cy = (height - 1) / 2
//! (pixel centres at integer coordinates, as in OpenCV and the Renderer).
CameraIntrinsics camera_intrinsics(int width, int height, double fovy_deg);

}  // namespace dlomimic::sim
