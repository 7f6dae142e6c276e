#pragma once
// One arm's running primitive as the TaskRunner sees it: started once from its spec when the
// combined state begins (TaskRunner::start_primitive, the one place the four kinds are told apart),
// then stepped every cycle and asked whether it is finished, without the runner knowing its kind.
//
// The four kinds wrap the primitives of this folder: RunningGrasp (GraspMotion), RunningSupport
// (SupportPrimitive), RunningManipulate (the HapticPrimitive of its chunk, or the position replay
// baseline) and RunningIdle (IdlePrimitive). step() and finished() never allocate and never throw.
#include <string>

#include "dlomimic/control/haptic_primitive.hpp"
#include "dlomimic/execution/grasp_motion.hpp"
#include "dlomimic/execution/idle_primitive.hpp"
#include "dlomimic/execution/support_primitive.hpp"
#include "dlomimic/execution/task_plan.hpp"

namespace dlomimic {

//! Why an arm's primitive stops the execution (None: it runs on).
enum class PrimitiveStop { None = 0, GraspFailed, SupportLost, InvalidInput };

class ArmPrimitive {
 public:
  virtual ~ArmPrimitive() = default;
  virtual Primitive kind() const = 0;
  //! One cycle from the arm's measured state: writes the pose and gripper command.
  virtual PrimitiveStop step(const ArmState& state, double dt, ArmCommand& command) = 0;
  virtual bool finished() const = 0;
  //! Whether the hand holds the tube (a Grasp after its verified close, Support, Manipulate).
  virtual bool holds_tube() const = 0;
  //! After a stop: why, appended to `message` (which holds the arm's name). Appends static text
  //! only, so a message with reserved capacity does not allocate.
  virtual void explain(std::string& message) const = 0;
};

//! Where a carry goes (TaskRunnerParams::absolute_carry, absolute_carry_height).
enum class CarryMode {
  Relative = 0,  //!< the demonstrated displacement from where the arm really is
  Absolute,      //!< to the demonstrated end position (base frame)
  Height,        //!< x, y as Relative, the height to the demonstrated end height (base z)
};

//! The start of a carry's demonstrated displacement (reference -> end) for `mode`. Relative: the
//! reference itself, so the arm moves by the displacement from where it really is. Absolute: the
//! reference moved to `actual`'s position, so the displacement ends at the demonstrated end
//! position (base frame). Height: only the reference's height moved to `actual`'s, so the carry
//! ends at the demonstrated end height. The rotation stays the demonstrated relative rotation.
Vector7 carry_start(const Vector7& reference, const Vector7& actual, CarryMode mode);

class RunningGrasp final : public ArmPrimitive {
 public:
  RunningGrasp(const GraspMotionParams& params, const GripCheck& grip_check) : motion_(params, grip_check) {}
  //! Towards `target` (the vision-based grasp pose, base frame); with spec.carry_to the carry.
  Status start(const ArmState& state, const GraspSpec& spec, const Vector7& target, CarryMode carry);
  Primitive kind() const override { return Primitive::Grasp; }
  PrimitiveStop step(const ArmState& state, double dt, ArmCommand& command) override;
  bool finished() const override { return motion_.finished(); }
  bool holds_tube() const override {
    return motion_.phase() == GraspMotion::Phase::Lift || motion_.phase() == GraspMotion::Phase::Done;
  }
  void explain(std::string& message) const override;
  const GraspMotion& motion() const { return motion_; }

 private:
  GraspMotion motion_;
};

class RunningSupport final : public ArmPrimitive {
 public:
  RunningSupport(const SupportParams& params, const GripCheck& grip_check) : support_(params, grip_check) {}
  //! Holds the current pose, or first repeats spec.motion (relative or absolute carry).
  Status start(const ArmState& state, const SupportSpec& spec, CarryMode carry);
  Primitive kind() const override { return Primitive::Support; }
  PrimitiveStop step(const ArmState& state, double dt, ArmCommand& command) override;
  bool finished() const override { return support_.finished(); }
  bool holds_tube() const override { return true; }
  void explain(std::string& message) const override;

 private:
  SupportPrimitive support_;
};

class RunningManipulate final : public ArmPrimitive {
 public:
  //! The haptic primitive of the spec's chunk (reset to the current pose), or with `replay` the
  //! baseline of a pure position replay: the demonstrated poses at the demonstrated speed (tau
  //! advances by dt / trajectory dt per cycle), ignoring the wrench. Holds `grip_force` [N]. Both
  //! follow the reference moved by `reference_offset` (base frame) [m]: the registration.
  Status start(const ArmState& state, HapticPrimitive& haptic, bool replay, double grip_force,
               const Vector3& reference_offset = Vector3::Zero());
  Primitive kind() const override { return Primitive::Manipulate; }
  PrimitiveStop step(const ArmState& state, double dt, ArmCommand& command) override;
  bool finished() const override;
  bool holds_tube() const override { return true; }
  void explain(std::string& message) const override;

 private:
  HapticPrimitive* haptic_ = nullptr;
  bool replay_ = false;
  double replay_tau_ = 0.0;  // replay: reference index [samples]
  double grip_force_ = 0.0;
};

class RunningIdle final : public ArmPrimitive {
 public:
  explicit RunningIdle(const IdleParams& params) : idle_(params) {}
  Status start(const ArmState& state, const IdleSpec& spec) { return idle_.reset(state, spec.rest); }
  Primitive kind() const override { return Primitive::Idle; }
  PrimitiveStop step(const ArmState& state, double dt, ArmCommand& command) override;
  bool finished() const override { return idle_.finished(); }
  bool holds_tube() const override { return false; }
  void explain(std::string& /*message*/) const override {}

 private:
  IdlePrimitive idle_;
};

}  // namespace dlomimic
