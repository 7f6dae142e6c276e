#pragma once
// Autonomous execution of a TaskPlan on a RobotInterface at its control rate (1 kHz): walks the
// combined states, runs both arms' primitives every cycle (Grasp motion, Support, Manipulate =
// HapticPrimitive on the measured wrench, Idle), moves on when the primitives of the current state
// are finished (and the grasp was verified), and records every cycle in the demonstration schema
// (docs/demonstration_format.md) into a preallocated block that Python drains with
// DemonstrationWriter.append_block.
//
// run(max_cycles) returns to the caller (Python, with the GIL released meanwhile) when:
//   NeedGraspTarget  a Grasp is about to start: the caller does the look-and-move vision and calls
//                    set_grasp_target(arm, pose) (pending_grasp_arm(), pending_grasp() say which);
//   BlockFull        the recording block is full: drain block_*(), clear_block(), run again;
//   CyclesDone       max_cycles ran;
//   Done             the last state finished (success of the plan, not of the task);
//   Timeout          the execution took longer than params.timeout;
//   SafetyStop / PhysicsError / InvalidInput  from the robot (message());
//   GraspFailed      a grasp verification failed (message() names arm, measured grasp point);
//   SupportLost      a supporting arm lost the tube;
//   RobotFault       the robot reported a non-finite state (pose, wrench, gripper opening or
//                    command; that cycle is not recorded), or, paced by a CyclePacer, a cycle
//                    overran its deadline by more than the pacer's max_overrun.
// The terminal reasons are sticky: run() returns them again without stepping. Never throws itself
// and never allocates after construction (the message buffer is fixed). An exception raised by the
// robot's methods (a Python robot's RobotError) leaves run(); the runner is then stopped
// (RobotFault, sticky) and the caller holds the arms (run_plan does).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dlomimic/control/admittance_params.hpp"
#include "dlomimic/control/haptic_primitive.hpp"
#include "dlomimic/control/paper_constants.hpp"
#include "dlomimic/control/time_warp.hpp"
#include "dlomimic/execution/arm_primitive.hpp"
#include "dlomimic/execution/cycle_pacer.hpp"
#include "dlomimic/execution/force_stats.hpp"
#include "dlomimic/execution/grasp_motion.hpp"
#include "dlomimic/execution/grip_check.hpp"
#include "dlomimic/execution/idle_primitive.hpp"
#include "dlomimic/execution/internal_force_regulator.hpp"
#include "dlomimic/execution/min_jerk_motion.hpp"
#include "dlomimic/execution/support_primitive.hpp"
#include "dlomimic/execution/task_plan.hpp"
#include "dlomimic/robot/robot_interface.hpp"
#include "dlomimic/teleop/recording_block.hpp"

namespace dlomimic {

struct TaskRunnerParams {
  AdmittanceParams admittance;       //!< Manipulate: eqs. (1)-(3) (paper: condition of Table I)
  //! Manipulate: eq. (4), TimeWarp's defaults the paper's (delta_tau 1.2, delta_tau_min 0.2
  //! [samples/cycle], p_tau 10 [samples/(cycle m)]); valid by construction (TimeWarp's constructor
  //! checks it). Each haptic primitive runs a copy from tau = 0.
  TimeWarp time_warp;
  double manipulate_grip_force = 60.0;  //!< grip held during Manipulate [N]
  GraspMotionParams grasp;
  SupportParams support;
  IdleParams idle;
  //! Grasp verification and Support loss detection by the gripper opening, for a robot that reports
  //! grasp_point = NaN (no contact sensing); unused while the grasp point is measured.
  GripCheck grip_check;
  double timeout = 600.0;            //!< give up after this long [s] of robot time
  int block_capacity = 1000;         //!< recorded cycles per block [-]
  //! Baseline "pure position replay" (paper Sec. III-A: "a direct position replay ... is likely to
  //! fail"): Manipulate commands the demonstrated pose at the demonstrated speed (tau advances by
  //! dt / trajectory dt per cycle), ignoring the wrench; no admittance, no time warping.
  bool replay = false;
  //! Where a Grasp's carry (GraspSpec::carry_to) and a moving Support (SupportSpec::motion) go
  //! (documented choice).
  //! false (default), relative: the demonstrated displacement is repeated from where the arm
  //! really is (the vision-based grasp pose, the Support's start pose), so the carried tube keeps
  //! its demonstrated placement relative to where it was grasped; as the tube starts where it lay
  //! in the demonstration, that placement is right with respect to the testbed whatever the base
  //! error. true, absolute: the position goes to the demonstrated end pose in the base frame (the
  //! paper's "position control based on a reference pose"), off by the base error like the
  //! haptic references; the rotation is the same in both.
  bool absolute_carry = false;
  //! With absolute_carry false (ignored when true: that already ends at the demonstrated height):
  //! the carry's x and y relative as above, its END HEIGHT the demonstrated one (base z)
  //! (documented choice, beyond the paper's "position control based on a reference pose"). The base
  //! error is planar, so the demonstrated heights hold in the base frame whatever it is, while
  //! the height at which the vision finds the tube does not: a tube that stands higher than the
  //! demonstrated one (a lighter or a stiffer tube) is grasped higher, and the relative carry then
  //! carries it higher by as much (docs/results.md, "Other tubes and clips").
  bool absolute_carry_height = false;
  //! The carry mode of absolute_carry and absolute_carry_height.
  CarryMode carry_mode() const {
    if (absolute_carry) return CarryMode::Absolute;
    return absolute_carry_height ? CarryMode::Height : CarryMode::Relative;
  }
  //! Before the look of a Grasp, the grasping arm moves its hand by this offset from where it is
  //! (base frame; y mirrored for the right arm, so +y = outwards) [m]: at rest the hand hangs right
  //! above the marker it is going to grasp and the forearm hides it from the head camera.
  //! Zero = look from where the hand is. The motion is an Idle primitive (params `idle`): a
  //! re-grasping arm that still holds the tube releases and retreats first.
  Vector3 look_offset = Vector3(-0.10, 0.25, 0.05);
  //! Re-grasp retries (beyond the paper; 0 = the paper's single try): a Grasp whose verification
  //! fails backs off and tries again, at most this many times per grasp [-]. The back-off is an Idle
  //! primitive (params `idle`: open, retreat along -approach) to the failed grasp pose raised by
  //! `retry_backoff` and moved by `look_offset` (so the camera sees the marker again); then run()
  //! returns NeedGraspTarget for a new look (grasp_attempt() counts the retries) and the Grasp
  //! starts again from there. The other arm's primitive runs on (a Support keeps holding).
  int grasp_retries = 0;
  double retry_backoff = 0.05;  //!< lift of the back-off above the failed grasp pose, base +z [m]
  //! Internal-force regulation (beyond the paper; enabled = false: the paper's position-controlled
  //! Support): while both hands hold the tube (measured: grasp point, or the gripper opening
  //! without contact sensing), the arm in a Support yields along the line between the hands so
  //! that f_int stays inside [lower, upper] (internal_force_regulator.hpp). That covers the
  //! hand-over carry (the other arm's Grasp after its close) and the moving Support (presenting the
  //! tube while the other hand still lets go of it).
  InternalForceBand internal_force_band;
  //! Reference registration (beyond the paper; false: the paper's references as demonstrated):
  //! every Manipulate reference position (haptic and replay) is moved by the horizontal (x, y)
  //! offset of the plan's FIRST grasp, located grasp position (set_grasp_target) - demonstrated
  //! one (its last try). The tube starts where it lay in the demonstration, so that offset is the
  //! base error seen from the base (a base error e moves the testbed by -e); the registered
  //! references keep their demonstrated placement relative to the testbed, as the relative
  //! carries do. Documented choices (docs/execution.md): only the first grasp (later ones find
  //! the tube where the execution left it), only x and y (the base error is planar, the located
  //! height has its own bias), no yaw.
  bool register_references = false;
  //! The settle phase of every Manipulate (beyond the paper; enabled = false: the paper's
  //! primitive): once its reference has ended, the haptic primitive integrates the remaining
  //! position error into its wrench reference until the hand is within `tolerance` of the
  //! demonstrated end pose or `duration` has passed (haptic_primitive.hpp). Not used by the replay.
  SettleParams settle;
  Vector7 base_pose = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();  //!< recorded base pose
                                     //!< in the world [x y z qw qx qy qz] (the base does not move)

  void validate() const;  //!< ParameterError naming the field and value
};

//! Where a safety stop happened: the combined state, the arm (the one whose measured |f| is the
//! larger in the cycle that stopped: the robot stops on a force beyond its threshold), that force
//! and the robot time.
struct SafetyStopSite {
  int step = -1;                //!< index into plan().steps (-1: no safety stop)
  Arm arm = Arm::Left;
  double force = ForceStats::kNone;  //!< |f| of that arm [N]
  double time = ForceStats::kNone;   //!< robot time [s]
};

//! Why `TaskRunner::run` returned, or why a session stopped. The first three are pauses of a
//! session (the runner wants a grasp target, its block is full, its cycles are done); the rest
//! end it. `MarkerNotFound` and `Interrupted` are never returned by the runner: the session loop
//! (Python `run_plan`) stops with them when the locator cannot see a marker or on Ctrl-C.
enum class RunReason {
  NeedGraspTarget = 0, BlockFull, CyclesDone, Done, Timeout, SafetyStop, PhysicsError,
  InvalidInput, GraspFailed, SupportLost, RobotFault, MarkerNotFound, Interrupted
};
//! The reason's name as recorded and bound to Python ("need_grasp_target", "done", ...).
const char* to_string(RunReason reason);

class TaskRunner {
 public:
  //! One recorded stream's rows, (capacity, cols).
  using Block = RecordingBlock::Stream;

  //! Validates plan and params (ParameterError), builds one HapticPrimitive per chunk and the
  //! recording block. The robot must outlive the runner. Starts at state 0 on the first run().
  TaskRunner(RobotInterface& robot, TaskPlan plan, const TaskRunnerParams& params);
  TaskRunner(const TaskRunner&) = delete;  // active_ points into this object
  TaskRunner& operator=(const TaskRunner&) = delete;

  //! Runs up to max_cycles control cycles; with a pacer, each cycle is paced to the wall clock.
  RunReason run(std::int64_t max_cycles, CyclePacer* pacer = nullptr);
  //! The grasp pose for the pending Grasp (base frame). InvalidInput if no grasp is pending for
  //! that arm or the pose is not finite / not unit.
  Status set_grasp_target(Arm arm, const Vector7& pose);

  //! Arm whose Grasp waits for a target (valid after NeedGraspTarget).
  Arm pending_grasp_arm() const { return pending_arm_; }
  //! The plan's spec of that Grasp (reference grasp pose, arc length); nullptr if the current
  //! state has no Grasp of that arm (before the first NeedGraspTarget).
  const GraspSpec* pending_grasp() const;

  int current_step() const { return step_; }            //!< index into plan().steps
  std::int64_t cycles() const { return cycles_; }       //!< control cycles run
  double start_time() const { return t0_; }             //!< robot time at the first cycle [s]
  //! Robot time of the last recorded cycle [s] (start_time() before any); known without asking
  //! the robot, so also after the robot failed.
  double last_time() const { return last_time_; }
  double elapsed() const;                               //!< robot time since the first cycle [s]
  const std::string& message() const { return message_; }
  const TaskPlan& plan() const { return plan_; }
  const TaskRunnerParams& params() const { return params_; }
  //! Peak |f| of the measured wrench during Manipulate, per arm [N] (the state a cycle starts
  //! from, the figure of the older tables; force_stats() has every kind, from the recorded cycles).
  const std::array<double, 2>& peak_force() const { return peak_force_; }
  //! Peak |f| per arm and primitive kind and the peak internal force, from every recorded cycle.
  const ForceStats& force_stats() const { return force_stats_; }
  //! Re-grasp retries used by the grasp of the current state (0: its first try).
  int grasp_attempt() const { return grasp_attempt_; }
  //! Why the last retried grasp failed ("" if none did): "<arm> grasp failed: ...".
  const char* last_grasp_failure() const { return retry_failure_; }
  //! The Support's internal-force regulation (internal_force_band): its offset d and largest |d|.
  const InternalForceRegulator& internal_force_regulator() const { return force_regulator_; }
  //! The reference registration's offset [m] (base frame, z = 0; zero before the first grasp or
  //! with register_references off): what the next Manipulate's reference is moved by.
  Vector3 reference_offset() const;
  //! Arm a's offset of its last grasp: vision-based grasp position - demonstrated one [m]
  //! (zero before its first grasp), measured with register_references on or off.
  const Vector3& grasp_offset(Arm arm) const { return grasp_offset_[static_cast<std::size_t>(arm)]; }
  //! Where the safety stop happened (step -1 if the run did not end in one).
  const SafetyStopSite& safety_stop() const { return safety_stop_; }
  //! Time each step started, robot time [s] (NaN for steps not reached).
  const std::vector<double>& step_start_times() const { return step_times_; }
  //! The haptic primitive of chunk i (its log: tau, e, gains).
  const HapticPrimitive& haptic(int chunk) const { return *haptic_[static_cast<std::size_t>(chunk)]; }
  int n_haptic() const { return static_cast<int>(haptic_.size()); }

  // ---- the recording block (rows [0, block_size()) valid)
  int block_size() const { return block_.size(); }
  void clear_block() { block_.clear(); }
  //! Stream names in the order of block(i): kRecordedStreams (t, left/pose, ..., testbed_pose),
  //! then step (the index of the combined state, execution only).
  static const std::vector<std::string>& stream_names();
  const Block& block(int stream) const { return block_.stream(stream); }
  //! The whole block (its streams named by spec(i)).
  const RecordingBlock& recording() const { return block_; }

 private:
  RunReason run_cycles(std::int64_t max_cycles, CyclePacer* pacer);
  RunReason enter_step();
  //! Starts arm a's primitive of the current state from its spec (the one dispatch on the kind)
  //! and makes it the arm's active primitive.
  Status start_primitive(std::size_t a, const PrimitiveSpec& spec, const ArmState& state);
  //! Names the first non-finite field of the arms' states in fault_text_; false if there is one.
  bool state_finite();
  bool step_finished() const;
  RunReason fail(RunReason reason, const char* what);
  void record();
  //! Whether arm a's hand holds the tube in the cycle just run.
  bool holds_tube(std::size_t a) const;

  RobotInterface& robot_;
  TaskPlan plan_;
  TaskRunnerParams params_;
  std::vector<std::unique_ptr<HapticPrimitive>> haptic_;
  std::array<RunningGrasp, 2> grasp_;
  std::array<RunningSupport, 2> support_;
  std::array<RunningManipulate, 2> manipulate_;
  std::array<RunningIdle, 2> idle_;
  std::array<ArmPrimitive*, 2> active_{};  // each arm's primitive of the current state
  std::array<IdlePrimitive, 2> look_;      // a grasping arm clears the view before its look
  std::array<ArmCommand, 2> command_;
  std::array<bool, 2> have_target_{};
  std::array<Vector7, 2> target_;
  std::array<Vector3, 2> grasp_offset_;  // located - demonstrated grasp position [m], each arm's last grasp
  int first_grasp_step_ = -1;            // the step of the plan's first grasp (-1: none started yet)
  Vector3 first_grasp_offset_ = Vector3::Zero();  // its offset [m] (its last try)
  int step_ = 0;
  bool entered_ = false;
  bool support_started_ = false;  // stage 1 of the current step begun
  bool presenting_ = false;       // a supporting arm presents / a grasping arm clears the view
  std::array<bool, 2> looking_{};  // a grasping arm clears the view (look_ to the look pose)
  bool started_ = false;
  Arm pending_arm_ = Arm::Left;
  std::int64_t cycles_ = 0;
  double t0_ = 0.0;
  double last_time_ = 0.0;
  char fault_text_[200] = {0};
  bool terminal_ = false;
  RunReason terminal_reason_ = RunReason::Done;
  std::string message_;
  std::array<double, 2> peak_force_{};
  //! Backs arm a off after its failed grasp and prepares the new look (grasp_retries).
  void retry_grasp(std::size_t a, const ArmState& state);

  //! The Support arm's offset along the line between the hands this cycle (internal_force_band).
  void regulate_internal_force(const TaskStep& step, double dt);

  ForceStats force_stats_;
  InternalForceRegulator force_regulator_;
  int yielding_arm_ = -1;     // the arm the regulator moves this cycle (-1: none)
  int grasp_attempt_ = 0;     // retries of the current state's grasp
  int retrying_arm_ = -1;     // the arm whose grasp restarts (stage 2 starts only it), -1: none
  char retry_failure_[240] = {0};
  SafetyStopSite safety_stop_;
  std::vector<double> step_times_;
  RecordingBlock block_;
};

}  // namespace dlomimic
