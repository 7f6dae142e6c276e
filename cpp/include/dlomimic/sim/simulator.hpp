#pragma once
// The MuJoCo simulation of the tube-mounting scene: owns mjModel/mjData, steps the physics and
// senses what the robot senses (end-effector poses, wrist wrenches, gripper state, grasp points)
// plus the ground truth (tube centerline, constraint status, testbed pose).
//
// Frames: everything per arm (poses, wrenches) is in the ROBOT BASE frame (body `base`); the tube
// centerline is available in the world or the base frame; the testbed frame is the world frame
// moved to the table-top centre (scene.hpp).
//
// Errors: the constructor and the setters taking names throw ParameterError; step() never throws:
// MuJoCo warnings (mjWARN_BADQACC instability, contact/constraint buffer full, bad qpos/qvel/ctrl)
// and MuJoCo errors make it return Status::PhysicsError and fault() names the simulated time and
// the warning. MuJoCo resets its state silently after a bad acceleration; the simulator then stays
// faulted (every step() returns PhysicsError) until reset() or restore(), so a run never continues
// on a silently reset state.
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"
#include "dlomimic/robot/robot_interface.hpp"
#include "dlomimic/sim/scene.hpp"
#include "dlomimic/sim/state_log.hpp"

namespace dlomimic::sim {

//! Which frame a set of points is expressed in.
enum class Frame { World = 0, Base = 1 };

//! A full snapshot of the simulation, for restore(). MuJoCo 2.2 has no mj_getState, and copying
//! only qpos/qvel/act/ctrl/warmstart/applied forces and calling mj_forward is NOT bit-exact (the
//! next step differs at ~1e-17: mj_forward leaves solver by-products that mj_step reuses), so the
//! snapshot holds a complete copy of mjData (mj_copyData, a few MB) plus the simulator's own state.
struct SimState {
  double time = 0.0;                        //!< simulated time [s]
  std::shared_ptr<const mjData> data;       //!< complete copy of mjData
  int nq = 0, nv = 0, nu = 0, nbody = 0;    //!< sizes of the model it came from
  std::array<double, 3> base_offset{};      //!< dx [m], dy [m], dyaw [rad] of the base
  std::array<double, 2> gripper_command{};  //!< 0 = open, > 0 = closing force [N]
  std::array<Vector6, 2> wrench_noise;      //!< noise sample of the current step [N, Nm]
  std::mt19937_64 rng;                      //!< noise generator state
};

class Simulator {
 public:
  //! Generates the MJCF of `params` and loads it. Throws ParameterError (bad parameters) or
  //! SimulationError (MuJoCo could not compile the model).
  explicit Simulator(const SceneParams& params = SceneParams());
  //! Loads an arbitrary MJCF text (e.g. a tiny test model). Arms, tube and testbed are found by
  //! name if present; the per-arm/tube accessors throw ParameterError when the model lacks them.
  //! `params` only supplies the numbers the text cannot (tube segments, walls); pass the ones the
  //! text was generated from.
  explicit Simulator(const std::string& mjcf, const SceneParams& params = SceneParams());
  //! Loads an MJCF file with MuJoCo's own file loading: <include> files, meshes and textures are
  //! resolved relative to it. The model must have every name the simulator needs (docs/scene_names.md,
  //! required_names()); one ParameterError lists every missing name. `params` supplies what the
  //! file cannot (the markers' colours for vision, tube segments, wall sizes): pass the numbers the
  //! scene was built for. SimulationError if MuJoCo cannot compile it.
  static std::unique_ptr<Simulator> from_mjcf_path(const std::string& path,
                                                   const SceneParams& params = SceneParams());
  //! The names (type:name) a full scene of `params` must have: both arms' joints, actuators,
  //! finger joints and geoms, sites and F/T sensors; the base; the tube bodies tube/seg0..N-1 and
  //! the marker geoms; the testbed, its constraint bodies and walls; the head camera.
  static std::vector<std::string> required_names(const SceneParams& params);
  //! Those of required_names(params) that `model` lacks, plus "joint:tube/root (...)" when no
  //! segment of the tube carries a free joint.
  static std::vector<std::string> missing_names(const mjModel* model, const SceneParams& params);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  const mjModel* model() const { return model_; }
  mjData* data() { return data_; }
  const mjData* data() const { return data_; }
  const SceneParams& params() const { return params_; }
  const std::string& mjcf() const { return mjcf_; }

  //! Simulated time [s].
  double time() const { return data_->time; }
  //! Physics step [s].
  double timestep() const { return model_->opt.timestep; }

  //! Advances n physics steps. Applies the arms' gravity compensation (the LWR's joint controller
  //! does this on the real robot) each step, then checks MuJoCo's warning counters. Returns Ok or
  //! PhysicsError (see fault()). Never throws, never allocates.
  //! Each step is mj_step2 (actuation, acceleration, constraint forces, integration) followed by
  //! mj_step1 of the NEW state (kinematics, collision, constraint set-up, velocities): the same
  //! MuJoCo calls in the same order as mj_step1 + mj_step2 per step, but the position and velocity
  //! quantities (poses, contacts, Jacobians) are current between steps, so whoever senses the
  //! state needs no extra mj_kinematics. Every function that edits the state (reset, restore,
  //! set_base_offset, set_tube_pose) ends with mj_forward to keep that so; code that writes
  //! data()->qpos itself must call mj_forward too.
  Status step(int n = 1);

  //! Per-step figures summed since reset() (or clear_step_stats()), for profiles.
  struct StepStats {
    std::int64_t steps = 0;        //!< physics steps [-]
    double contacts = 0.0;         //!< sum of mjData.ncon [-]
    double constraint_rows = 0.0;  //!< sum of mjData.nefc [-]
    double solver_iterations = 0.0;  //!< sum of mjData.solver_iter [-]
  };
  const StepStats& step_stats() const { return stats_; }
  void clear_step_stats() { stats_ = StepStats(); }
  //! Why the last step failed ("" when it did not).
  const std::string& fault() const { return fault_; }
  //! True while the simulator refuses to step (after a PhysicsError, until reset()/restore()).
  bool faulted() const { return !fault_.empty(); }

  //! Back to the "home" keyframe (arms at home, grippers open, tube at its start, t = 0); keeps the
  //! base offset and the noise settings, reseeds the noise generator with the seed last given.
  void reset();
  SimState save() const;
  //! Restores a snapshot of this simulator; throws ParameterError if it comes from another model.
  void restore(const SimState& state);

  // ---- the state for re-rendering (state_log.hpp)
  //! Starts logging the state (qpos and the base offset) at `rate_hz` [Hz] into room for
  //! `capacity` samples, replacing any previous log; the current state is the first sample. Every
  //! step() then offers its new state (a comparison per step, a copy of qpos per sample; no
  //! allocation). ParameterError for a rate that is not finite and > 0 or capacity < 1.
  void start_state_log(double rate_hz = StateLog::kDefaultRateHz, int capacity = 256);
  //! Stops and deletes the log.
  void stop_state_log() { state_log_.reset(); }
  //! The running log (drain it with take: times(), qpos(), base_offsets(), clear()), or nullptr.
  StateLog* state_log() { return state_log_.get(); }
  const StateLog* state_log() const { return state_log_.get(); }
  //! Number of generalized positions, mjModel.nq [-].
  int nq() const { return model_->nq; }
  //! The generalized positions mjData.qpos (nq,) (free joints [m] and unit quaternions, ball
  //! joints unit quaternions, hinges [rad], slides [m]).
  Eigen::VectorXd qpos() const;
  //! Puts the scene in a recorded configuration: qpos (nq,) as qpos() gives it, velocities zero,
  //! then mj_forward (poses, contacts and cameras current). For viewing a recorded state, not for
  //! continuing a run (restore() does that). ParameterError naming the size or the first
  //! non-finite entry.
  void set_qpos(const Eigen::Ref<const Eigen::VectorXd>& qpos);

  // ---- uncertainty
  //! Moves the robot base by (dx, dy) [m] and dyaw [rad] relative to SceneParams' base pose
  //! (modifies the model's base body pose; the arm joints keep their angles). Call before or at
  //! reset(); the change is visible at once (mj_forward).
  void set_base_offset(double dx, double dy, double dyaw);
  std::array<double, 3> base_offset() const { return base_offset_; }
  //! Gaussian noise on the wrist wrenches: standard deviations [N], [Nm] and the seed. 0 = off.
  void set_wrench_noise(double force_std, double torque_std, std::uint64_t seed);

  // ---- per arm (base frame)
  bool has_arm(Arm arm) const;
  //! End-effector (site `<arm>/ee`) pose [x y z qw qx qy qz] in the base frame.
  Vector7 ee_pose(Arm arm) const;
  Vector7d joint_positions(Arm arm) const;   //!< [rad]
  Vector7d joint_velocities(Arm arm) const;  //!< [rad/s]
  Vector7d joint_targets(Arm arm) const;     //!< the servo set-points [rad]
  //! Sets the joint servo set-points (the low-level command of the Cartesian controller).
  //! Returns InvalidInput (nothing changed) if any value is not finite; values outside the joint
  //! limits are clamped to them by the actuators' ctrlrange.
  Status set_joint_targets(Arm arm, const Eigen::Ref<const Vector7d>& q);
  //! External wrench ON the end-effector [fx fy fz tx ty tz], base frame, torques about the
  //! end-effector point (site `<arm>/ee`), the weight of the gripper beyond the sensor removed,
  //! plus the noise sample of the current step. [N, Nm]
  Vector6 wrench(Arm arm) const;
  //! 0 opens the gripper, > 0 closes it with that force per finger [N] (clamped to
  //! gripper_max_force). InvalidInput for a negative or non-finite force (nothing changed).
  Status set_gripper(Arm arm, double force);
  double gripper_command(Arm arm) const;  //!< last accepted command [N]
  double gripper_opening(Arm arm) const;  //!< distance between the finger pads [m]
  //! Arc length of the tube held between the fingers [m], from the contacts of BOTH fingers with
  //! the tube: mean over the pad-tube contacts of (segment index + projection of the contact point
  //! on the segment axis) * segment length. 0 when not both fingers touch the tube.
  double grasp_point(Arm arm) const;

  // ---- tube, testbed (ground truth)
  int tube_segments() const { return static_cast<int>(tube_bodies_.size()); }
  double tube_segment_length() const { return segment_length_; }
  //! (N+1, 3) points of the tube axis from arc length 0 to the end [m], in `frame`.
  Eigen::Matrix<double, Eigen::Dynamic, 3> tube_centerline(Frame frame = Frame::World) const;
  //! Puts the tube straight, at rest, with arc length 0 at `pose`'s position and the tube axis
  //! along `pose`'s x axis (pose [x y z qw qx qy qz] in `frame`; the quaternion is normalised).
  //! For tests and set-ups; throws ParameterError for a non-finite pose or a model without tube.
  void set_tube_pose(const Eigen::Ref<const Vector7>& pose, Frame frame = Frame::World);
  //! Per constraint: does the tube pass through its gap? The centerline polyline crosses the
  //! constraint's mid cross-section (the vertical plane across the gap, halfway along the walls)
  //! at a point strictly between the walls (|x| < gap/2 in the constraint frame) and between the
  //! table top and the wall tops (0 < z < wall_height).
  std::vector<bool> constraint_status() const;
  //! Pose of the testbed frame (table-top centre) in the base frame.
  Vector7 testbed_pose() const;
  //! Pose of constraint i's frame (gap centre on the table top, y along the walls) in `frame`.
  Vector7 constraint_pose(int i, Frame frame = Frame::World) const;
  //! Pose of the base frame in the world.
  Vector7 base_pose() const;

 private:
  struct ArmIds {
    bool present = false;
    std::array<int, 7> qpos{}, dof{}, actuator{};
    int gripper_actuator = -1, finger_a_qpos = -1, finger_b_qpos = -1;
    int ee_site = -1, ft_site = -1, gripper_body = -1, finger_a_geom = -1, finger_b_geom = -1;
    int force_adr = -1, torque_adr = -1;
    double payload_mass = 0.0;  //!< mass beyond the F/T sensor [kg]
  };
  struct FromFile {};
  Simulator(FromFile, const std::string& path, const SceneParams& params);
  void load(const std::string& mjcf);
  void load_file(const std::string& path);
  void finish_load();
  void resolve_names();
  const ArmIds& arm_ids(Arm arm) const;
  void sample_noise();
  void move_base(double dx, double dy, double dyaw);  // model only, no mj_forward
  Pose base_world() const;
  // Contact-based grasp point of one finger: sum of arc lengths and count of its tube contacts.
  void finger_tube_contacts(int finger_geom, double& sum, int& count) const;

  SceneParams params_;
  std::string mjcf_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::array<ArmIds, 2> arms_;
  std::vector<int> tube_bodies_;   // body id per segment
  std::vector<int> body_segment_;  // body id -> tube segment index (-1: not the tube)
  int tube_root_qpos_ = -1, tube_root_dof_ = -1;  // the tube's free joint
  int tube_root_segment_ = -1;                     // the segment that carries it
  double segment_length_ = 0.0;
  int base_body_ = -1, testbed_body_ = -1;
  std::vector<int> constraint_bodies_;
  std::array<double, 3> base_pos0_{}, base_quat0_{};  // unused padding removed below
  Eigen::Vector3d base_default_pos_ = Eigen::Vector3d::Zero();
  double base_default_yaw_ = 0.0;
  std::array<double, 3> base_offset_{};
  std::array<double, 2> gripper_command_{};
  std::array<Vector6, 2> wrench_noise_{Vector6::Zero(), Vector6::Zero()};
  double force_std_ = 0.0, torque_std_ = 0.0;
  std::uint64_t seed_ = 0;
  std::mt19937_64 rng_;
  std::array<int, mjNWARNING> warning_count_{};
  std::string fault_;
  StepStats stats_;
  std::unique_ptr<StateLog> state_log_;
};

//! MuJoCo's stage timers (mjData.timer) run only while the global mjcb_time callback is set. On:
//! a steady clock in seconds (every model in the process, a few clock reads per step); off: none.
void enable_stage_timers(bool on);

}  // namespace dlomimic::sim
