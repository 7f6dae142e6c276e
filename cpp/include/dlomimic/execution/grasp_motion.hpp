#pragma once
// The motion of the Grasp primitive (paper Sec. IV-A-5, look-and-move): given the grasp pose (from
// vision: the marker position and grasp_orientation(R_ref, n)), approach a pre-grasp pose
// `approach` above it along the approach axis (the end-effector z axis, out of the palm), descend,
// close the gripper with `grip_force`, verify the grasp through the sensed grasp point, and lift by
// `lift` (base +z) and/or carry the tube as the demonstration did until the end of the grasp state. Position control through RobotInterface::command_pose.
// Phases: Approach (gripper open) -> Descend -> Close (wait `close_time`) -> Verify -> Lift -> Done,
// or Failed (finished() stays false, failure() says why): the gripper closed on nothing (grasp point
// 0 after `verify_time`), or on the tube at the wrong place (|y - y_target| > tolerance). A robot
// without contact sensing reports grasp point NaN: the grasp is then verified by the gripper opening
// (GripCheck: closed on something about the tube's diameter), the place along the tube is not.
#include "dlomimic/execution/grip_check.hpp"
#include "dlomimic/execution/min_jerk_motion.hpp"
#include "dlomimic/execution/support_primitive.hpp"

namespace dlomimic {

struct GraspMotionParams {
  double approach = 0.08;      //!< pre-grasp distance behind the grasp pose along -approach [m]
  double grip_force = 60.0;    //!< closing force [N]
  double close_time = 0.6;     //!< time the gripper needs to close [s]
  double verify_time = 0.4;    //!< further time allowed for the grasp point to appear [s]
  double tolerance = 0.05;     //!< admissible |grasp point - target arc length| [m]
  double lift = 0.0;           //!< lift after the grasp, base +z [m]
  //! A carry that ends higher than the grasp rises straight up to its end height first and then
  //! moves across (as a hand lifts a held tube clear of walls before carrying it over them), instead
  //! of one straight line, on which the tube dragged over constraint 2's walls on the offset testbed
  //! layout. false: the straight line (the inline layout's committed results).
  bool lift_first = true;
  double settle_time = 0.2;    //!< hold at the pre-grasp and the grasp pose before moving on [s]
  //! Force-limited descent (beyond the paper; 0 = off, the paper's position control): the descent
  //! ends as soon as the measured |f| exceeds this contact force [N] (the fingers touched the tube
  //! or the table), and the gripper closes there (the measured position, the target's rotation)
  //! instead of pushing on to the grasp pose, possibly into the robot's safety stop. The lift or
  //! carry after the verified grasp then starts from there (shifted by the same correction).
  double contact_force = 0.0;
  MinJerkParams motion = {0.12, 0.6, 0.4};  //!< speeds of approach, descent, lift

  void validate() const;  //!< ParameterError naming the field and value
};

class GraspMotion {
 public:
  enum class Phase { Approach = 0, Descend, Close, Verify, Lift, Done, Failed };

  explicit GraspMotion(const GraspMotionParams& params = GraspMotionParams(),
                       const GripCheck& grip_check = GripCheck());
  //! Starts from `state` towards `target` (grasp pose, base frame) expecting the tube at arc
  //! length `arc_length` [m] between the fingers. InvalidInput for non-finite inputs (-> Failed).
  Status reset(const ArmState& state, const Vector7& target, double arc_length);
  //! Same, and after the verified grasp carry the tube by the displacement from `reference` (the
  //! demonstrated grasp pose) to `reference_end` (the demonstrated pose at the end of the grasp
  //! state), applied relative to `target` (see PrimitiveSpec::carry_to).
  Status reset(const ArmState& state, const Vector7& target, double arc_length,
               const Vector7& reference, const Vector7& reference_end);
  //! One cycle. Ok while running, Finished once done (verified); InvalidInput when Failed.
  Status step(const ArmState& state, double dt, ArmCommand& command);
  bool finished() const { return phase_ == Phase::Done; }
  bool failed() const { return phase_ == Phase::Failed; }
  //! Why it failed ("" otherwise); static text, names the measured grasp point.
  const char* failure() const { return failure_; }
  Phase phase() const { return phase_; }
  double measured_grasp_point() const { return measured_; }
  //! With contact_force: whether the descent ended on contact, and how far short of the planned
  //! grasp pose along the approach axis it closed [m].
  bool stopped_on_contact() const { return stopped_on_contact_; }
  double contact_offset() const { return contact_offset_; }
  const Vector7& target() const { return target_; }

 private:
  void move(Phase phase, const Vector7& from, const Vector7& to);

  GraspMotionParams params_;
  GripCheck grip_check_;
  Phase phase_ = Phase::Failed;
  Vector7 target_ = Vector7::Zero();
  Vector7 pregrasp_ = Vector7::Zero();
  Vector7 hold_ = Vector7::Zero();
  Vector7 carried_ = Vector7::Zero();  // pose after the lift/carry
  Vector7 raised_ = Vector7::Zero();   // lift_first: the grasp pose at the carried height
  bool carry_pending_ = false;         // lift_first: the move across follows the rise
  bool stopped_on_contact_ = false;
  double contact_offset_ = 0.0;
  double arc_length_ = 0.0;
  double measured_ = 0.0;
  MinJerkMotion motion_;
  double phase_time_ = 0.0;
  double gripper_ = 0.0;
  const char* failure_ = "not started";
  char failure_text_[160] = {0};
};

const char* to_string(GraspMotion::Phase phase);

}  // namespace dlomimic
