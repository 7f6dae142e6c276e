#pragma once
// The 1 kHz teleoperation loop of a demonstration: per arm a model of the operator's hand drives the
// master device of a BilateralCoupling, whose slave command goes to the robot; every cycle the
// robot's state is recorded into a RecordingBlock.
//
// Hand model (per arm): the operator moves an INTENDED pose x_i along a minimum-jerk path
// (Flash & Hogan 1985: s(u) = 10u^3 - 15u^4 + 6u^5, the bell-shaped speed profile of human reaching)
// between waypoints; the hand is an impedance that pulls the master handle towards it,
//   f_hand = K_h (x_i - x_m) + D_h (v_i - v_m)   (rotation: K_hr log(q_i q_m^-1) + D_hr (w_i - w_m)),
// plus an optional deliberate push `hand_force` (e.g. pressing the tube down into a constraint).
// f_hand is the master-side force input of the coupling; the slave-side input is the wrench the
// robot measures, so the hand feels the contact through the coupling (BilateralCoupling::state()
// .feedback) and stops short of where it intended when the tube meets a wall.
//
// One cycle: hand force -> coupling step (f_hand, measured wrench) -> command_pose(slave command),
// command_gripper -> robot.step() -> record the sensed state. run() never allocates or throws.
#include <array>

#include "dlomimic/robot/robot_interface.hpp"
#include "dlomimic/teleop/bilateral_coupling.hpp"
#include "dlomimic/teleop/recording_block.hpp"

namespace dlomimic {

//! The operator's hand as an impedance on the master handle.
struct HandParams {
  double stiffness = 1500.0;            //!< K_h [N/m] (human arm, co-contracted: 0.5-3 kN/m)
  double damping = 120.0;               //!< D_h [Ns/m]
  double rotational_stiffness = 40.0;   //!< K_hr [Nm/rad]
  double rotational_damping = 2.5;      //!< D_hr [Nms/rad]
  double max_force = 60.0;              //!< bound on |f_hand| (what a hand pushes with) [N]
  double max_torque = 8.0;              //!< bound on |tau_hand| [Nm]
  //! Reflex: when the force felt through the coupling (the filtered slave force) exceeds this,
  //! the hand gives way: its intended pose jumps to where the master handle is, so it stops
  //! pushing (a human does not keep pushing into a force that rises sharply) [N].
  double reflex_force = 50.0;

  //! Throws ParameterError naming the first field that is not finite and > 0, with its value.
  void validate() const;
};

struct TeleopSessionParams {
  BilateralCouplingParams coupling;  //!< both arms
  HandParams hand;                   //!< both arms
  int block_capacity = 1000;         //!< samples per recorded block (1 s at 1 kHz) [-]
  //! Cut-off of the first-order low-pass on the measured wrench before it enters the coupling
  //! [Hz] (the F/T signal of a real teleoperator is filtered too; unfiltered contact impulses of a
  //! gripper pressing the tube on the table make the force loop chatter). The RECORDED wrench is
  //! the unfiltered measurement.
  double wrench_filter_hz = 15.0;
};

class TeleopSession {
 public:
  //! Drives `robot` (must outlive the session); `base_pose` is the robot base pose in the world
  //! recorded with every sample (fixed during a demonstration, paper Sec. IV-B). Throws
  //! ParameterError for bad parameters. Calls reset().
  TeleopSession(RobotInterface& robot, const TeleopSessionParams& params, const Vector7& base_pose);

  //! Couplings, intended poses and master handles at the robot's current end-effector poses, at
  //! rest, no push, gripper commands as the robot reports them; clears the block.
  void reset();

  //! The hand moves its intended pose from where it is now to `pose` [x y z qw qx qy qz] (base
  //! frame) along a minimum-jerk path of `duration` [s] (0: at once). ParameterError for a
  //! non-finite/zero-quaternion pose or a negative duration.
  void move_to(Arm arm, const Vector7& pose, double duration);
  //! A deliberate hand force/torque [N, Nm] added to the impedance force (0 to stop pushing).
  void set_push(Arm arm, const Vector6& wrench);
  //! Gripper command for the following cycles: 0 opens, > 0 closes with that force [N].
  void set_gripper(Arm arm, double force);

  //! Runs n control cycles, recording each into block() (cleared first; n <= block capacity, else
  //! only the capacity is run). Stops early at the first cycle the robot does not return Ok and
  //! returns that status (fault(): the robot's message). Never allocates or throws.
  Status run(int n);

  //! Open-loop replay (no coupling, no hand): cycle k commands left_pose.row(k) /
  //! right_pose.row(k) and the gripper forces left_gripper[k] / right_gripper[k] directly, steps
  //! and records. Runs min(rows, block capacity) cycles; stops at the first cycle that is not Ok.
  //! The rows must have equal lengths (else InvalidInput, nothing run). Never allocates or throws.
  Status replay(const Eigen::Ref<const RowMatrix7>& left_pose,
                const Eigen::Ref<const RowMatrix7>& right_pose,
                const Eigen::Ref<const Eigen::VectorXd>& left_gripper,
                const Eigen::Ref<const Eigen::VectorXd>& right_gripper);

  //! How many times the hand's reflex fired on `arm` since reset().
  int reflexes(Arm arm) const { return reflexes_[index(arm)]; }
  //! True while the intended pose of `arm` is still moving along its path.
  bool moving(Arm arm) const;
  //! The intended pose of the hand now [x y z qw qx qy qz].
  Vector7 intended_pose(Arm arm) const;
  //! Hand force/torque on the master handle of the last cycle [N, Nm].
  const Vector6& hand_wrench(Arm arm) const { return hand_wrench_[index(arm)]; }
  const BilateralCoupling& coupling(Arm arm) const { return couplings_[index(arm)]; }
  const RecordingBlock& block() const { return block_; }
  double time() const { return robot_.time(); }
  const std::string& fault() const { return robot_.fault(); }
  const TeleopSessionParams& params() const { return params_; }

 private:
  struct Path {
    Vector3 p0 = Vector3::Zero(), p1 = Vector3::Zero();
    Quaternion q0 = Quaternion::Identity(), q1 = Quaternion::Identity();
    double t0 = 0.0, duration = 0.0;  // [s]
  };
  static int index(Arm arm) { return static_cast<int>(arm); }
  // Intended pose and twist of the path at time t.
  void sample_path(const Path& path, double t, Vector3& p, Quaternion& q, Vector3& v,
                   Vector3& w) const;

  RobotInterface& robot_;
  TeleopSessionParams params_;
  Vector7 base_pose_;
  std::array<BilateralCoupling, 2> couplings_;
  std::array<Path, 2> paths_;
  std::array<Vector6, 2> push_{Vector6::Zero(), Vector6::Zero()};
  std::array<Vector6, 2> hand_wrench_{Vector6::Zero(), Vector6::Zero()};
  std::array<double, 2> gripper_{};
  std::array<int, 2> reflexes_{};
  std::array<Vector6, 2> wrench_filtered_{Vector6::Zero(), Vector6::Zero()};
  RecordingBlock block_;
};

}  // namespace dlomimic
