#pragma once
// The Support primitive (paper Sec. III): hold the tube still at the pose the arm had when the
// state began, gripper closed, while the other arm grasps (position control through
// RobotInterface::command_pose). Optionally it first repeats the demonstrated motion of the
// supporting arm (a demonstrator often lifts the tube with the holding hand to present it to the
// other one): the displacement from the demonstrated pose at the start of the state to the one at
// its end, applied to the current pose, as a minimum-jerk motion. It is finished once that motion
// is done (at once without it); the combined state ends when the other arm's grasp is done. It watches the grasp: if the tube slips out of
// the fingers (grasp point 0 for longer than `loss_time`), lost() becomes true and the runner
// reports it. With grasp point NaN (no contact sensing) the tube counts as lost when the gripper
// opening leaves the tube's diameter (GripCheck) for longer than `loss_time`.
#include "dlomimic/error.hpp"
#include "dlomimic/execution/grip_check.hpp"
#include "dlomimic/execution/min_jerk_motion.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

//! One cycle's command of an arm.
struct ArmCommand {
  Vector7 pose = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();  //!< end-effector pose, base frame [m]
  double gripper = 0.0;  //!< gripper command: 0 = open, > 0 = close with [N]
};

struct SupportParams {
  double grip_force = 60.0;  //!< closing force held on the tube [N]
  double loss_time = 0.1;    //!< grasp point 0 for this long = the tube was lost [s]
  MinJerkParams motion = {0.08, 0.5, 0.5};  //!< speeds of the demonstrated support motion
  //! A support motion that ends higher rises straight up to its end height first and then moves
  //! across (the holding hand lifts the tube clear of the walls before carrying it over them; on the
  //! offset testbed layout the straight line dragged it over constraint 2's walls).
  //! false: one straight line (the inline layout's committed results).
  bool lift_first = true;

  //! Throws ParameterError naming the field and value unless grip_force > 0, loss_time >= 0.
  void validate() const;
};

class SupportPrimitive {
 public:
  explicit SupportPrimitive(const SupportParams& params = SupportParams(),
                            const GripCheck& grip_check = GripCheck());
  //! Holds the current pose from now on.
  Status reset(const ArmState& state);
  //! Moves by the displacement reference -> reference_end (position + R_end R^T), then holds.
  Status reset(const ArmState& state, const Vector7& reference, const Vector7& reference_end);
  //! One cycle: the held pose and the grip force. InvalidInput if dt or the grasp point is
  //! infinite (NaN = not measured is allowed).
  Status step(const ArmState& state, double dt, ArmCommand& command);
  bool finished() const { return time_ >= motion_.duration() + (two_moves_ ? across_.duration() : 0.0); }
  bool lost() const { return lost_; }
  const Vector7& setpoint() const { return setpoint_; }

 private:
  SupportParams params_;
  GripCheck grip_check_;
  Vector7 setpoint_ = Vector7::Zero();
  double empty_time_ = 0.0;
  double time_ = 0.0;
  MinJerkMotion motion_;   // the motion, or with lift_first its rise
  MinJerkMotion across_;   // lift_first: the move across after the rise
  bool two_moves_ = false;
  bool lost_ = false;
};

}  // namespace dlomimic
