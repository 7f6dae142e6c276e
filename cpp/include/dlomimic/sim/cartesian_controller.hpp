#pragma once
// Cartesian control of one 7-DoF arm of the MuJoCo model: takes a commanded end-effector pose (the
// `<arm>/ee` site, robot base frame) every control cycle and produces joint position targets for
// the joint servos (the `<arm>/joint1..7` position actuators).
//
// Per cycle (update()):
//   1. the commanded pose is rate-limited (SafetyLimits speeds and accelerations, limit_motion()):
//      the limited target x_l moves towards the command at most at v, w, ramping its velocity;
//   2. the end-effector displacement asked of the IK is dx = (x_l,k - x_l,k-1) + K dt (x_l - x_t),
//      the feed-forward of the limited target plus a correction of the error of the KINEMATIC pose
//      x_t = FK(q_t) of the joint targets, saturated to v dt, w dt;
//   3. dq from the damped-least-squares IK (robot/differential_ik.hpp) with the 6x7 Jacobian of
//      the ee site at q_t, null-space posture and joint-limit avoidance, joint step limited to
//      qd_max dt;
//   4. the joint targets integrate dq: q_t += dq, clamped to the joint limits, to a maximal lead
//      over the measured joints (when the arm is blocked) and to the joint step limit.
// The joint servos (stiff position loops with the arm's gravity compensated, Simulator::step) then
// track q_t. Why the kinematic pose and not the measured one: correcting the MEASURED error
// integrates it into the joint targets, i.e. an integrator in the inner position loop; in contact
// that turns the servo stiffness into an ever-growing force and an outer admittance (the paper's
// m = 8 kg, d = 600 Ns/m, k = 400 N/m) would see a closed loop with damping ratio
// k / sqrt(K kc d) ~ 0.1 (kc ~ 6000 N/m the arm's Cartesian servo stiffness): it rang and hit the
// force limit in our tests. With the kinematic error the arm behaves as a stiff spring about
// FK(q_t): in contact f = kc (x_t - x), which an admittance handles at any gain. In free space the
// gravity-compensated servos have no steady-state error, so commanded poses are still reached
// within 1 mm / 1 mrad through the physics. Unreachable poses degrade gracefully: the damping
// bounds dq near singularities, the targets stay within the joint limits, and the arm settles as
// close as it can.
//
// Kinematics: the IK's forward kinematics and Jacobian walk the arm's own chain of bodies from
// `base` to the `<arm>/ee` site (read once from the model: body offsets, hinge anchors and axes),
// the same composition as mj_kinematics + mj_jacSite restricted to the 7 joints (tested equal to
// them), without touching an mjData: the scene's other ~50 bodies (the tube, the other arm) cost
// nothing, and the physics is not disturbed. measured_pose() reads the live mjData's site_xpos,
// which must be current (Simulator::step leaves it so). No allocation after construction.
#include <mujoco/mujoco.h>

#include <array>
#include <vector>

#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"
#include "dlomimic/robot/differential_ik.hpp"
#include "dlomimic/robot/robot_interface.hpp"
#include "dlomimic/robot/safety.hpp"

namespace dlomimic::sim {

//! Parameters of the Cartesian controller of one arm.
struct CartesianControllerParams {
  DifferentialIkParams ik;       //!< damped least squares, null space, joint limits
  //! K, correction rate of the kinematic pose error x_l - FK(q_t) [1/s]; a purely numerical loop
  //! (no physics in it), so it may be fast: 200/s removes the linearisation drift of each step.
  double tracking_gain = 200.0;
  double max_joint_lead = 0.15;  //!< bound on |q_target - q| per joint (anti-windup) [rad]
  double limit_clearance = 0.01; //!< the targets stay this far inside the joint limits [rad]
};

//! Throws ParameterError naming the field and value if a parameter is out of range.
void validate(const CartesianControllerParams& params);

//! The end-effector pose of a site in the frame of a body (both from the live mjData).
Pose site_pose_in_body(const mjModel* model, const mjData* data, int site_id, int body_id);

class CartesianController {
 public:
  //! Resolves `<arm>/joint1..7`, `<arm>/ee` and the body `base` in the model and the chain of
  //! bodies between them; throws ParameterError naming what is missing, or a chain that is not a
  //! serial chain of the 7 hinge joints below `base`.
  CartesianController(const mjModel* model, Arm arm, const CartesianControllerParams& params,
                      const SafetyLimits& limits);

  //! Takes the state in `data` as the new start: command = limited target = measured pose,
  //! joint targets = measured joints. Sets the preferred posture to the measured joints unless one
  //! was set explicitly. Needs current kinematics.
  void reset(const mjData* data);

  //! Sets the commanded pose [x y z qw qx qy qz] (base frame). Non-finite or non-unit (|q| off by
  //! more than 1e-3) -> Status::InvalidInput, the previous command is kept. The quaternion is
  //! normalised.
  Status command_pose(const Eigen::Ref<const Vector7>& pose);

  //! One control cycle of period dt [s]: see the file comment. Needs the live kinematics current
  //! only for measured_pose().
  //! Returns Ok; never throws, never allocates.
  Status update(const mjData* data, double dt);

  //! Freezes the arm where it is (safety stop): joint targets = measured joints, command =
  //! limited target = measured pose. Needs current kinematics.
  void hold(const mjData* data);

  //! Joint position targets for the servos, in the order joint1..7 [rad].
  const Vector7d& joint_targets() const { return q_target_; }
  //! The measured end-effector pose of the last update/reset (base frame).
  const Pose& measured_pose() const { return measured_; }
  //! FK of the joint targets at the start of the last update (base frame).
  const Pose& kinematic_pose() const { return kinematic_; }
  //! The rate-limited target the IK tracks (base frame).
  const Pose& limited_target() const { return limited_.pose; }
  //! The last commanded pose (base frame).
  const Pose& commanded_pose() const { return commanded_; }
  //! Diagnostics of the last IK step.
  const DifferentialIkResult& last_ik() const { return ik_; }
  //! The 6x7 Jacobian [linear; angular] of the ee site at the joint targets of the last update
  //! (before its step), base frame.
  const Matrix67& jacobian() const { return J_; }
  //! Preferred posture of the null-space task [rad].
  const Vector7d& preferred_posture() const { return q_pref_; }
  //! Sets the preferred posture [rad]; throws ParameterError if not finite.
  void set_preferred_posture(const Eigen::Ref<const Vector7d>& q);
  //! Joint limits [rad] (+-inf for an unlimited joint).
  const Vector7d& lower_limits() const { return q_lo_; }
  const Vector7d& upper_limits() const { return q_hi_; }
  //! qpos addresses and dof addresses of joint1..7 in the model.
  const std::array<int, 7>& qpos_addresses() const { return qpos_adr_; }
  const std::array<int, 7>& dof_addresses() const { return dof_adr_; }
  int site_id() const { return site_id_; }
  int base_body_id() const { return base_id_; }
  Arm arm() const { return arm_; }
  const SafetyLimits& limits() const { return limits_; }

 private:
  void measure(const mjData* data);
  // Forward kinematics of q_target_ along the chain (site pose and, if wanted, Jacobian).
  void target_kinematics(bool with_jacobian);

  // One body of the chain from `base` (exclusive) to the site's body: its frame relative to its
  // parent, and its hinge (joint index into q, -1 for none) with anchor and axis in its frame.
  struct ChainBody {
    Vector3 pos = Vector3::Zero();
    Quaternion quat = Quaternion::Identity();
    int joint = -1;
    Vector3 anchor = Vector3::Zero();
    Vector3 axis = Vector3::UnitZ();
    double q0 = 0.0;  // the model's qpos0 of the hinge [rad]
  };

  const mjModel* model_;
  Arm arm_;
  CartesianControllerParams params_;
  SafetyLimits limits_;
  std::array<int, 7> qpos_adr_{};
  std::array<int, 7> dof_adr_{};
  int site_id_ = -1;
  int base_id_ = -1;
  Vector7d q_lo_, q_hi_;
  Vector7d q_pref_ = Vector7d::Zero();
  bool posture_set_ = false;
  std::vector<ChainBody> chain_;     // base -> site body, allocated once
  Vector3 site_pos_ = Vector3::Zero();  // the site in its body's frame
  Quaternion site_quat_ = Quaternion::Identity();
  Matrix67 J_ = Matrix67::Zero();    // (6 x 7) [linear; angular], base frame
  Vector7d q_ = Vector7d::Zero();
  Vector7d q_target_ = Vector7d::Zero();
  Pose measured_, commanded_, kinematic_;
  LimitedMotion limited_;
  DifferentialIkResult ik_;
};

}  // namespace dlomimic::sim
