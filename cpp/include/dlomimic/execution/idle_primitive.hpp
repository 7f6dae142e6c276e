#pragma once
// The Idle primitive (paper Sec. III): release whatever the arm holds, back off, move to the rest
// pose with a minimum-jerk motion and hold it (position control). Phases:
//   Release: open the gripper and keep the pose for `release_time` (only if the gripper was
//            closed or the arm held the tube when the state began);
//   Retreat: move `retreat` back along the approach axis (-z of the end-effector), so the open
//            fingers leave the tube instead of dragging it (skipped with retreat = 0 or nothing
//            to release);
//   Move:    minimum-jerk motion to above the rest pose, at the height max(current z, rest z) +
//            `transfer_clearance` (never descending while crossing: the tube and the walls lie
//            below), then Down: minimum-jerk to the rest pose (straight to it when the rest pose
//            is less than 2 cm away horizontally; nothing when already there);
//   Hold:    hold the rest pose; finished() from here on.
#include "dlomimic/execution/min_jerk_motion.hpp"
#include "dlomimic/execution/support_primitive.hpp"

namespace dlomimic {

struct IdleParams {
  double release_time = 0.5;  //!< time the open gripper needs to let go [s]
  double retreat = 0.06;      //!< back-off along -approach after a release [m]
  double transfer_clearance = 0.03;  //!< crossing height above max(start, rest) z [m]
  MinJerkParams motion;       //!< speeds of the retreat and the move to rest

  void validate() const;  //!< ParameterError naming the field and value
};

class IdlePrimitive {
 public:
  enum class Phase { Release = 0, Retreat, Move, Down, Hold };

  explicit IdlePrimitive(const IdleParams& params = IdleParams());
  //! Starts from `state` towards `rest` [x y z qw qx qy qz] (base frame). InvalidInput for a
  //! non-finite rest pose or state (the primitive then holds the current pose).
  Status reset(const ArmState& state, const Vector7& rest);
  //! One cycle. Ok while moving, Finished once holding the rest pose.
  Status step(const ArmState& state, double dt, ArmCommand& command);
  bool finished() const { return phase_ == Phase::Hold; }
  Phase phase() const { return phase_; }
  const Vector7& rest() const { return rest_; }

 private:
  void enter(Phase phase, const Vector7& from);

  IdleParams params_;
  Phase phase_ = Phase::Hold;
  Vector7 rest_ = Vector7::Zero();
  Vector7 hold_ = Vector7::Zero();
  MinJerkMotion motion_;
  double phase_time_ = 0.0;
};

const char* to_string(IdlePrimitive::Phase phase);

}  // namespace dlomimic
