#include "dlomimic/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>

namespace dlomimic::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// MuJoCo reports errors through the global mju_user_error hook and then (in 2.2) carries on if
// the hook returns, which after e.g. a stack overflow would corrupt memory. The hook therefore
// records the message and longjmp's back to the guarded call that is running on this thread
// (only MuJoCo's C frames and the trivial hook are skipped: no C++ destructor is bypassed, and no
// C++ exception ever crosses a C frame); the simulator then reports the error and stays faulted
// until reset. Outside a guarded call (loading) the message is only recorded.
thread_local std::jmp_buf* t_jump = nullptr;
thread_local char t_error[512] = "";
thread_local char t_warning[512] = "";

void on_mujoco_error(const char* msg) {
  std::snprintf(t_error, sizeof t_error, "%s", msg);
  if (t_jump != nullptr) std::longjmp(*t_jump, 1);
}

void on_mujoco_warning(const char* msg) { std::snprintf(t_warning, sizeof t_warning, "%s", msg); }

mjtNum steady_seconds() {
  using Clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

void install_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = on_mujoco_error;
    mju_user_warning = on_mujoco_warning;
  });
}

const char* warning_name(int w) {
  switch (w) {
    case mjWARN_INERTIA: return "near-singular inertia matrix (mjWARN_INERTIA)";
    case mjWARN_CONTACTFULL: return "contact buffer full (mjWARN_CONTACTFULL)";
    case mjWARN_CNSTRFULL: return "constraint buffer full (mjWARN_CNSTRFULL)";
    case mjWARN_VGEOMFULL: return "visual geom buffer full (mjWARN_VGEOMFULL)";
    case mjWARN_BADQPOS: return "bad number in qpos (mjWARN_BADQPOS)";
    case mjWARN_BADQVEL: return "bad number in qvel (mjWARN_BADQVEL)";
    case mjWARN_BADQACC: return "instability: bad number in qacc, MuJoCo reset the state (mjWARN_BADQACC)";
    case mjWARN_BADCTRL: return "bad number in ctrl (mjWARN_BADCTRL)";
    default: return "unknown warning";
  }
}

Pose pose_from(const double* pos, const double* quat) {
  Pose p;
  p.position = Vector3(pos[0], pos[1], pos[2]);
  p.orientation = Quaternion(quat[0], quat[1], quat[2], quat[3]);
  return p;
}

Pose pose_from_mat(const double* pos, const double* mat) {
  double quat[4];
  mju_mat2Quat(quat, mat);
  return pose_from(pos, quat);
}

// a^-1 * b
Pose relative(const Pose& a, const Pose& b) {
  Pose r;
  const Quaternion qi = a.orientation.conjugate();
  r.position = qi * (b.position - a.position);
  r.orientation = (qi * b.orientation).normalized();
  if (r.orientation.w() < 0) r.orientation.coeffs() *= -1.0;
  return r;
}

// step() reports its faults through this, so that the 1 kHz path does not allocate even when it
// fails: the message is formatted on the stack and copied into fault_'s reserved capacity.
constexpr std::size_t kFaultCapacity = 1280;  // > the prefix + t_error or t_warning (512 each)

void set_fault(std::string& fault, const char* kind, double t, const char* what, const char* detail) {
  char buffer[kFaultCapacity];
  std::snprintf(buffer, sizeof buffer, "%s at t = %.4f s%s%s%s%s", kind, t, what[0] ? ": " : "", what,
                detail[0] ? ": " : "", detail);
  fault.assign(buffer);
}

}  // namespace

void enable_stage_timers(bool on) { mjcb_time = on ? steady_seconds : nullptr; }

Simulator::Simulator(const SceneParams& params) : params_(params) {
  load(generate_mjcf(params_));
}

Simulator::Simulator(const std::string& mjcf, const SceneParams& params) : params_(params) {
  validate(params_);
  load(mjcf);
}

Simulator::~Simulator() {
  if (data_ != nullptr) mj_deleteData(data_);
  if (model_ != nullptr) mj_deleteModel(model_);
}

void Simulator::load(const std::string& mjcf) {
  install_handlers();
  fault_.reserve(kFaultCapacity);
  mjcf_ = mjcf;
  // Load from memory through a virtual file system (no temporary file on disk).
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* name = "dlomimic_scene.xml";
  if (mj_makeEmptyFileVFS(&vfs, name, static_cast<int>(mjcf.size())) != 0) {
    mj_deleteVFS(&vfs);
    throw SimulationError("cannot allocate the MuJoCo virtual file for the scene");
  }
  const int file = mj_findFileVFS(&vfs, name);
  std::memcpy(vfs.filedata[file], mjcf.data(), mjcf.size());
  char error[1000] = "";
  t_error[0] = '\0';
  model_ = mj_loadXML(name, &vfs, error, sizeof error);
  mj_deleteVFS(&vfs);
  if (model_ == nullptr) {
    throw SimulationError(std::string("MuJoCo cannot compile the scene: ") + error +
                          (t_error[0] ? std::string(" (") + t_error + ")" : std::string()));
  }
  finish_load();
}

Simulator::Simulator(FromFile, const std::string& path, const SceneParams& params) : params_(params) {
  validate(params_);
  load_file(path);
}

std::unique_ptr<Simulator> Simulator::from_mjcf_path(const std::string& path, const SceneParams& params) {
  return std::unique_ptr<Simulator>(new Simulator(FromFile{}, path, params));
}

void Simulator::load_file(const std::string& path) {
  install_handlers();
  fault_.reserve(kFaultCapacity);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParameterError("Simulator.from_mjcf_path: cannot read '" + path + "'");
  mjcf_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  // MuJoCo's own file loading (no VFS): includes, meshes and textures relative to the file.
  char error[1000] = "";
  t_error[0] = '\0';
  model_ = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (model_ == nullptr) {
    throw SimulationError("MuJoCo cannot compile '" + path + "': " + error +
                          (t_error[0] ? std::string(" (") + t_error + ")" : std::string()));
  }
  const std::vector<std::string> missing = missing_names(model_, params_);
  if (!missing.empty()) {
    mj_deleteModel(model_);
    model_ = nullptr;
    std::string list;
    for (const auto& n : missing) list += (list.empty() ? "" : ", ") + n;
    throw ParameterError("'" + path + "' lacks " + std::to_string(missing.size()) +
                         " of the names the simulator needs (docs/scene_names.md): " + list);
  }
  finish_load();
}

std::vector<std::string> Simulator::required_names(const SceneParams& params) {
  std::vector<std::string> names;
  for (Arm arm : kArms) {
    const std::string a = to_string(arm);
    for (int i = 1; i <= 7; ++i) names.push_back("joint:" + a + "/joint" + std::to_string(i));
    for (int i = 1; i <= 7; ++i) names.push_back("actuator:" + a + "/joint" + std::to_string(i));
    names.push_back("actuator:" + a + "/gripper");
    for (const char* f : {"finger_a", "finger_b"}) names.push_back("joint:" + a + "/" + f);
    for (const char* f : {"finger_a", "finger_b"}) names.push_back("geom:" + a + "/" + f);
    names.push_back("site:" + a + "/ee");
    names.push_back("site:" + a + "/ft");
    names.push_back("sensor:" + a + "/ft_force");
    names.push_back("sensor:" + a + "/ft_torque");
  }
  names.push_back("body:base");
  for (int i = 0; i < params.tube_segments; ++i) names.push_back("body:tube/seg" + std::to_string(i));
  for (std::size_t k = 0; k < params.markers.size(); ++k) {
    for (const char* h : {"_a", "_b"}) names.push_back("geom:tube/marker" + std::to_string(k) + h);
  }
  names.push_back("body:testbed");
  for (std::size_t c = 1; c <= params.constraints.size(); ++c) {
    const std::string cn = "testbed/c" + std::to_string(c);
    names.push_back("body:" + cn);
    names.push_back("geom:" + cn + "_wall_a");
    names.push_back("geom:" + cn + "_wall_b");
  }
  names.push_back("camera:head");
  return names;
}

std::vector<std::string> Simulator::missing_names(const mjModel* model, const SceneParams& params) {
  const std::pair<const char*, mjtObj> types[] = {
      {"joint", mjOBJ_JOINT}, {"actuator", mjOBJ_ACTUATOR}, {"geom", mjOBJ_GEOM}, {"site", mjOBJ_SITE},
      {"sensor", mjOBJ_SENSOR}, {"body", mjOBJ_BODY}, {"camera", mjOBJ_CAMERA}};
  std::vector<std::string> missing;
  for (const std::string& typed : required_names(params)) {
    const std::size_t colon = typed.find(':');
    const std::string type = typed.substr(0, colon), name = typed.substr(colon + 1);
    for (const auto& [label, obj] : types) {
      if (type == label && mj_name2id(model, obj, name.c_str()) < 0) missing.push_back(typed);
    }
  }
  // The tube floats: one of its segments (SceneParams.tube_root_segment) carries a free joint.
  bool floats = false;
  for (int i = 0; i < params.tube_segments; ++i) {
    const int b = mj_name2id(model, mjOBJ_BODY, ("tube/seg" + std::to_string(i)).c_str());
    floats = floats || (b >= 0 && model->body_jntnum[b] == 1 && model->jnt_type[model->body_jntadr[b]] == mjJNT_FREE);
  }
  if (!floats) missing.push_back("joint:tube/root (a free joint on one of the tube's segments)");
  return missing;
}

void Simulator::finish_load() {
  data_ = mj_makeData(model_);
  if (data_ == nullptr) throw SimulationError("MuJoCo cannot allocate mjData for the scene");
  resolve_names();
  reset();
}

void Simulator::resolve_names() {
  const mjModel* m = model_;
  for (Arm arm : kArms) {
    ArmIds& ids = arms_[static_cast<int>(arm)];
    const std::string a = to_string(arm);
    const int j1 = mj_name2id(m, mjOBJ_JOINT, (a + "/joint1").c_str());
    if (j1 < 0) continue;
    for (int i = 0; i < 7; ++i) {
      const std::string n = a + "/joint" + std::to_string(i + 1);
      const int j = mj_name2id(m, mjOBJ_JOINT, n.c_str());
      const int u = mj_name2id(m, mjOBJ_ACTUATOR, n.c_str());
      if (j < 0 || u < 0) throw ParameterError("model has '" + a + "/joint1' but no joint/actuator '" + n + "'");
      ids.qpos[i] = m->jnt_qposadr[j];
      ids.dof[i] = m->jnt_dofadr[j];
      ids.actuator[i] = u;
    }
    const auto need = [&](mjtObj type, const std::string& n) {
      const int id = mj_name2id(m, type, n.c_str());
      if (id < 0) throw ParameterError("model has arm '" + a + "' but no '" + n + "'");
      return id;
    };
    ids.gripper_actuator = need(mjOBJ_ACTUATOR, a + "/gripper");
    ids.finger_a_qpos = m->jnt_qposadr[need(mjOBJ_JOINT, a + "/finger_a")];
    ids.finger_b_qpos = m->jnt_qposadr[need(mjOBJ_JOINT, a + "/finger_b")];
    ids.finger_a_geom = need(mjOBJ_GEOM, a + "/finger_a");
    ids.finger_b_geom = need(mjOBJ_GEOM, a + "/finger_b");
    ids.ee_site = need(mjOBJ_SITE, a + "/ee");
    ids.ft_site = need(mjOBJ_SITE, a + "/ft");
    ids.gripper_body = m->site_bodyid[ids.ft_site];
    ids.payload_mass = m->body_subtreemass[ids.gripper_body];
    const int fs = need(mjOBJ_SENSOR, a + "/ft_force");
    const int ts = need(mjOBJ_SENSOR, a + "/ft_torque");
    ids.force_adr = m->sensor_adr[fs];
    ids.torque_adr = m->sensor_adr[ts];
    ids.present = true;
  }
  base_body_ = mj_name2id(m, mjOBJ_BODY, "base");
  testbed_body_ = mj_name2id(m, mjOBJ_BODY, "testbed");
  if (base_body_ >= 0) {
    base_default_pos_ = Eigen::Vector3d(m->body_pos[3 * base_body_], m->body_pos[3 * base_body_ + 1],
                                        m->body_pos[3 * base_body_ + 2]);
    const double* q = m->body_quat + 4 * base_body_;
    base_default_yaw_ = 2.0 * std::atan2(q[3], q[0]);  // the base is only ever rotated about z
  }
  tube_bodies_.clear();
  body_segment_.assign(m->nbody, -1);
  for (int i = 0;; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, ("tube/seg" + std::to_string(i)).c_str());
    if (b < 0) break;
    body_segment_[b] = i;
    tube_bodies_.push_back(b);
  }
  // The tube's tree may be rooted at any segment (SceneParams.tube_root_segment): find the one
  // with the free joint. Every segment's frame sits at its start with x along the tube, so the
  // centreline and the grasp point do not depend on the tree.
  tube_root_qpos_ = tube_root_dof_ = tube_root_segment_ = -1;
  for (std::size_t i = 0; i < tube_bodies_.size(); ++i) {
    const int b = tube_bodies_[i];
    if (m->body_jntnum[b] == 1 && m->jnt_type[m->body_jntadr[b]] == mjJNT_FREE) {
      tube_root_qpos_ = m->jnt_qposadr[m->body_jntadr[b]];
      tube_root_dof_ = m->jnt_dofadr[m->body_jntadr[b]];
      tube_root_segment_ = static_cast<int>(i);
    }
  }
  segment_length_ = 0.0;
  if (!tube_bodies_.empty()) {
    const int g = mj_name2id(m, mjOBJ_GEOM, "tube/seg0");  // capsule from 0 to l along x
    segment_length_ = g >= 0 && m->geom_type[g] == mjGEOM_CAPSULE ? 2.0 * m->geom_size[3 * g + 1]
                                                                  : params_.tube_length / tube_bodies_.size();
  }
  constraint_bodies_.clear();
  for (int i = 1;; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, ("testbed/c" + std::to_string(i)).c_str());
    if (b < 0) break;
    constraint_bodies_.push_back(b);
  }
}

const Simulator::ArmIds& Simulator::arm_ids(Arm arm) const {
  const ArmIds& ids = arms_[static_cast<int>(arm)];
  if (!ids.present) throw ParameterError(std::string("the model has no arm '") + to_string(arm) + "'");
  return ids;
}

bool Simulator::has_arm(Arm arm) const { return arms_[static_cast<int>(arm)].present; }

void Simulator::reset() {
  if (model_->nkey > 0) {
    mj_resetDataKeyframe(model_, data_, 0);
  } else {
    mj_resetData(model_, data_);
  }
  gripper_command_ = {0.0, 0.0};
  rng_.seed(seed_);
  wrench_noise_ = {Vector6::Zero(), Vector6::Zero()};
  if (base_body_ >= 0) move_base(base_offset_[0], base_offset_[1], base_offset_[2]);
  mj_forward(model_, data_);
  sample_noise();
  for (int w = 0; w < mjNWARNING; ++w) warning_count_[w] = data_->warning[w].number;
  fault_.clear();
  stats_ = StepStats();
}

void Simulator::set_base_offset(double dx, double dy, double dyaw) {
  if (!std::isfinite(dx) || !std::isfinite(dy) || !std::isfinite(dyaw)) {
    std::ostringstream s;
    s << "base offset must be finite, got dx=" << dx << ", dy=" << dy << ", dyaw=" << dyaw;
    throw ParameterError(s.str());
  }
  if (base_body_ < 0) throw ParameterError("the model has no body 'base'");
  move_base(dx, dy, dyaw);
  mj_forward(model_, data_);
}

void Simulator::start_state_log(double rate_hz, int capacity) {
  state_log_ = std::make_unique<StateLog>(model_->nq, rate_hz, capacity);
  state_log_->schedule(data_->time);
  state_log_->offer(data_->time, data_->qpos, base_offset_);
}

Eigen::VectorXd Simulator::qpos() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq);
}

void Simulator::set_qpos(const Eigen::Ref<const Eigen::VectorXd>& qpos) {
  if (qpos.size() != model_->nq) {
    throw ParameterError("set_qpos: qpos must have nq = " + std::to_string(model_->nq) +
                         " values (this model), got " + std::to_string(qpos.size()));
  }
  for (Eigen::Index i = 0; i < qpos.size(); ++i) {
    if (!std::isfinite(qpos[i])) {
      std::ostringstream s;
      s << "set_qpos: qpos must be finite, got " << qpos[i] << " at index " << i;
      throw ParameterError(s.str());
    }
  }
  Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = qpos;
  mju_zero(data_->qvel, model_->nv);
  mj_forward(model_, data_);
}

void Simulator::move_base(double dx, double dy, double dyaw) {
  base_offset_ = {dx, dy, dyaw};
  double* pos = model_->body_pos + 3 * base_body_;
  double* quat = model_->body_quat + 4 * base_body_;
  pos[0] = base_default_pos_[0] + dx;
  pos[1] = base_default_pos_[1] + dy;
  pos[2] = base_default_pos_[2];
  const double yaw = base_default_yaw_ + dyaw;
  quat[0] = std::cos(0.5 * yaw);
  quat[1] = 0.0;
  quat[2] = 0.0;
  quat[3] = std::sin(0.5 * yaw);
}

void Simulator::set_wrench_noise(double force_std, double torque_std, std::uint64_t seed) {
  if (!std::isfinite(force_std) || force_std < 0) {
    throw ParameterError("wrench noise force_std must be >= 0 N, got " + std::to_string(force_std));
  }
  if (!std::isfinite(torque_std) || torque_std < 0) {
    throw ParameterError("wrench noise torque_std must be >= 0 Nm, got " + std::to_string(torque_std));
  }
  force_std_ = force_std;
  torque_std_ = torque_std;
  seed_ = seed;
  rng_.seed(seed_);
  sample_noise();
}

void Simulator::sample_noise() {
  if (force_std_ == 0.0 && torque_std_ == 0.0) return;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (auto& w : wrench_noise_) {
    for (int k = 0; k < 3; ++k) w[k] = force_std_ * normal(rng_);
    for (int k = 3; k < 6; ++k) w[k] = torque_std_ * normal(rng_);
  }
}

Status Simulator::step(int n) {
  if (faulted()) return Status::PhysicsError;
  if (n <= 0) return Status::Ok;
  std::jmp_buf env;
  std::jmp_buf* const previous = t_jump;
  t_jump = &env;
  t_warning[0] = '\0';
  if (setjmp(env) != 0) {
    t_jump = previous;
    set_fault(fault_, "MuJoCo error", data_->time, t_error, "");
    return Status::PhysicsError;
  }
  for (int i = 0; i < n; ++i) {
    const double t_before = data_->time;
    // mj_step1 of this state ran at the end of the previous step (or mj_forward at a reset).
    // Gravity (and Coriolis) compensation of the arms, as the LWR's joint controller does: the
    // joint servos then only correct errors instead of carrying the arm's weight.
    for (const ArmIds& ids : arms_) {
      if (!ids.present) continue;
      for (int k = 0; k < 7; ++k) data_->qfrc_applied[ids.dof[k]] = data_->qfrc_bias[ids.dof[k]];
    }
    stats_.steps += 1;
    stats_.contacts += data_->ncon;
    stats_.constraint_rows += data_->nefc;
    mj_step2(model_, data_);
    stats_.solver_iterations += data_->solver_iter;
    mj_step1(model_, data_);  // the new state's positions, contacts and velocities
    for (int w = 0; w < mjNWARNING; ++w) {
      if (data_->warning[w].number != warning_count_[w]) {
        t_jump = previous;
        set_fault(fault_, "MuJoCo warning", t_before, warning_name(w), t_warning);
        warning_count_[w] = data_->warning[w].number;
        return Status::PhysicsError;
      }
    }
    if (data_->time < t_before) {  // a reset we did not ask for
      t_jump = previous;
      set_fault(fault_, "MuJoCo reset the state", t_before, "", "");
      return Status::PhysicsError;
    }
    if (state_log_) state_log_->offer(data_->time, data_->qpos, base_offset_);
  }
  t_jump = previous;
  sample_noise();
  return Status::Ok;
}

SimState Simulator::save() const {
  SimState s;
  mjData* copy = mj_makeData(model_);
  if (copy == nullptr) throw SimulationError("MuJoCo cannot allocate mjData for a snapshot");
  mj_copyData(copy, model_, data_);
  s.data = std::shared_ptr<const mjData>(copy, [](const mjData* d) { mj_deleteData(const_cast<mjData*>(d)); });
  s.time = data_->time;
  s.nq = model_->nq;
  s.nv = model_->nv;
  s.nu = model_->nu;
  s.nbody = model_->nbody;
  s.base_offset = base_offset_;
  s.gripper_command = gripper_command_;
  s.wrench_noise = wrench_noise_;
  s.rng = rng_;
  return s;
}

void Simulator::restore(const SimState& s) {
  if (!s.data) throw ParameterError("restore: the state is empty (use Simulator.save())");
  if (s.nq != model_->nq || s.nv != model_->nv || s.nu != model_->nu || s.nbody != model_->nbody) {
    std::ostringstream msg;
    msg << "restore: the state comes from another model (nq, nv, nu, nbody = " << s.nq << ", " << s.nv
        << ", " << s.nu << ", " << s.nbody << "; this model has " << model_->nq << ", " << model_->nv
        << ", " << model_->nu << ", " << model_->nbody << ")";
    throw ParameterError(msg.str());
  }
  if (base_body_ >= 0) move_base(s.base_offset[0], s.base_offset[1], s.base_offset[2]);
  mj_copyData(data_, model_, s.data.get());
  gripper_command_ = s.gripper_command;
  wrench_noise_ = s.wrench_noise;
  rng_ = s.rng;
  for (int w = 0; w < mjNWARNING; ++w) warning_count_[w] = data_->warning[w].number;
  fault_.clear();
}

// ---- per arm

Pose Simulator::base_world() const {
  if (base_body_ < 0) return Pose();
  return pose_from(data_->xpos + 3 * base_body_, data_->xquat + 4 * base_body_);
}

Vector7 Simulator::base_pose() const { return base_world().to_vector(); }

Vector7 Simulator::ee_pose(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  const Pose ee = pose_from_mat(data_->site_xpos + 3 * ids.ee_site, data_->site_xmat + 9 * ids.ee_site);
  return relative(base_world(), ee).to_vector();
}

Vector7d Simulator::joint_positions(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  Vector7d q;
  for (int i = 0; i < 7; ++i) q[i] = data_->qpos[ids.qpos[i]];
  return q;
}

Vector7d Simulator::joint_velocities(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  Vector7d qd;
  for (int i = 0; i < 7; ++i) qd[i] = data_->qvel[ids.dof[i]];
  return qd;
}

Vector7d Simulator::joint_targets(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  Vector7d q;
  for (int i = 0; i < 7; ++i) q[i] = data_->ctrl[ids.actuator[i]];
  return q;
}

Status Simulator::set_joint_targets(Arm arm, const Eigen::Ref<const Vector7d>& q) {
  const ArmIds& ids = arms_[static_cast<int>(arm)];
  if (!ids.present || !q.allFinite()) return Status::InvalidInput;
  for (int i = 0; i < 7; ++i) data_->ctrl[ids.actuator[i]] = q[i];
  return Status::Ok;
}

Vector6 Simulator::wrench(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  const mjModel* m = model_;
  const mjData* d = data_;
  // MuJoCo's force/torque sensors give the wrench that the parent (link7) exerts on the subtree
  // beyond the site (gripper and fingers), about the site, in the site frame (checked: at rest
  // with the fingers down the force reads +m g upwards). Statics of that subtree:
  // parent-on-subtree + weight + external = 0 (accelerations aside), so
  //   f_ext = -f_sensor - m g,   t_ext(site) = -t_sensor - (c - s) x m g;
  // then the torque is moved from the site to the end-effector point.
  Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->site_xmat + 9 * ids.ft_site);
  const Vector3 f_sensor = R * Vector3(d->sensordata + ids.force_adr);
  const Vector3 t_sensor = R * Vector3(d->sensordata + ids.torque_adr);
  const Vector3 gravity(m->opt.gravity[0], m->opt.gravity[1], m->opt.gravity[2]);
  const Vector3 weight = ids.payload_mass * gravity;
  const Vector3 site(d->site_xpos + 3 * ids.ft_site);
  const Vector3 com(d->subtree_com + 3 * ids.gripper_body);
  const Vector3 ee(d->site_xpos + 3 * ids.ee_site);
  const Vector3 f_ext = -f_sensor - weight;
  const Vector3 t_site = -t_sensor - (com - site).cross(weight);
  const Vector3 t_ee = t_site + (site - ee).cross(f_ext);
  const Quaternion qb = base_world().orientation.conjugate();
  Vector6 w;
  w.head<3>() = qb * f_ext;
  w.tail<3>() = qb * t_ee;
  return w + wrench_noise_[static_cast<int>(arm)];
}

Status Simulator::set_gripper(Arm arm, double force) {
  const ArmIds& ids = arms_[static_cast<int>(arm)];
  if (!ids.present || !std::isfinite(force) || force < 0) return Status::InvalidInput;
  const double f = std::min(force, params_.gripper_max_force);
  gripper_command_[static_cast<int>(arm)] = f;
  data_->ctrl[ids.gripper_actuator] = f > 0 ? -f : params_.gripper_open_force;
  return Status::Ok;
}

double Simulator::gripper_command(Arm arm) const {
  arm_ids(arm);
  return gripper_command_[static_cast<int>(arm)];
}

double Simulator::gripper_opening(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  return data_->qpos[ids.finger_a_qpos] + data_->qpos[ids.finger_b_qpos];
}

void Simulator::finger_tube_contacts(int finger_geom, double& sum, int& count) const {
  const mjModel* m = model_;
  const mjData* d = data_;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    int other = -1;
    if (con.geom1 == finger_geom) other = con.geom2;
    else if (con.geom2 == finger_geom) other = con.geom1;
    if (other < 0) continue;
    const int segment = body_segment_[m->geom_bodyid[other]];
    if (segment < 0) continue;
    const int b = tube_bodies_[segment];
    const double* x = d->xpos + 3 * b;
    const double* R = d->xmat + 9 * b;  // row-major: the body x axis is column 0
    const double along = (con.pos[0] - x[0]) * R[0] + (con.pos[1] - x[1]) * R[3] + (con.pos[2] - x[2]) * R[6];
    sum += segment * segment_length_ + std::clamp(along, 0.0, segment_length_);
    ++count;
  }
}

double Simulator::grasp_point(Arm arm) const {
  const ArmIds& ids = arm_ids(arm);
  if (tube_bodies_.empty()) return 0.0;
  double sum_a = 0.0, sum_b = 0.0;
  int n_a = 0, n_b = 0;
  finger_tube_contacts(ids.finger_a_geom, sum_a, n_a);
  finger_tube_contacts(ids.finger_b_geom, sum_b, n_b);
  if (n_a == 0 || n_b == 0) return 0.0;
  const double s = (sum_a + sum_b) / (n_a + n_b);
  // Arc length 0 means "not holding" (paper Sec. II); a grasp exactly at the tube's start is
  // physically impossible (the pad has a width), so nudging it off zero is not needed.
  return s;
}

// ---- tube, testbed

Eigen::Matrix<double, Eigen::Dynamic, 3> Simulator::tube_centerline(Frame frame) const {
  if (tube_bodies_.empty()) throw ParameterError("the model has no tube (bodies 'tube/seg0', ...)");
  const int n = static_cast<int>(tube_bodies_.size());
  Eigen::Matrix<double, Eigen::Dynamic, 3> points(n + 1, 3);
  for (int i = 0; i < n; ++i) {
    points.row(i) = Vector3(data_->xpos + 3 * tube_bodies_[i]).transpose();
  }
  const double* R = data_->xmat + 9 * tube_bodies_[n - 1];
  points.row(n) = points.row(n - 1) + segment_length_ * Eigen::RowVector3d(R[0], R[3], R[6]);
  if (frame == Frame::Base) {
    const Pose base = base_world();
    const Matrix3 Rt = base.orientation.conjugate().toRotationMatrix();
    for (int i = 0; i <= n; ++i) {
      points.row(i) = (Rt * (points.row(i).transpose() - base.position)).transpose();
    }
  }
  return points;
}

void Simulator::set_tube_pose(const Eigen::Ref<const Vector7>& pose, Frame frame) {
  if (tube_root_qpos_ < 0) throw ParameterError("the model has no tube with a free joint on a 'tube/seg<i>' body");
  if (!pose.allFinite() || pose.tail<4>().norm() < 1e-9) {
    std::ostringstream s;
    s << "set_tube_pose: pose must be finite with a non-zero quaternion, got [" << pose.transpose() << "]";
    throw ParameterError(s.str());
  }
  Pose p = Pose::from_vector(pose);
  p.orientation.normalize();
  if (frame == Frame::Base) {
    const Pose base = base_world();
    p.position = base.orientation * p.position + base.position;
    p.orientation = base.orientation * p.orientation;
  }
  // The root segment's frame is at arc length root * l along the straight tube's x axis.
  const Vector3 root_position =
      p.position + p.orientation * Vector3(tube_root_segment_ * segment_length_, 0.0, 0.0);
  const mjModel* m = model_;
  mjData* d = data_;
  for (size_t i = 0; i < tube_bodies_.size(); ++i) {
    const int b = tube_bodies_[i];
    for (int j = m->body_jntadr[b]; j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      const int qa = m->jnt_qposadr[j], da = m->jnt_dofadr[j];
      if (m->jnt_type[j] == mjJNT_FREE) {
        d->qpos[qa + 0] = root_position.x();
        d->qpos[qa + 1] = root_position.y();
        d->qpos[qa + 2] = root_position.z();
        d->qpos[qa + 3] = p.orientation.w();
        d->qpos[qa + 4] = p.orientation.x();
        d->qpos[qa + 5] = p.orientation.y();
        d->qpos[qa + 6] = p.orientation.z();
        for (int k = 0; k < 6; ++k) d->qvel[da + k] = 0.0;
      } else if (m->jnt_type[j] == mjJNT_BALL) {
        d->qpos[qa] = 1.0;
        d->qpos[qa + 1] = d->qpos[qa + 2] = d->qpos[qa + 3] = 0.0;
        for (int k = 0; k < 3; ++k) d->qvel[da + k] = 0.0;
      }
    }
  }
  mj_forward(model_, data_);
}

std::vector<bool> Simulator::constraint_status() const {
  const auto centre = tube_centerline(Frame::World);
  std::vector<bool> status(constraint_bodies_.size(), false);
  for (size_t c = 0; c < constraint_bodies_.size(); ++c) {
    const int b = constraint_bodies_[c];
    const std::string cn = "testbed/c" + std::to_string(c + 1);
    const int wa = mj_name2id(model_, mjOBJ_GEOM, (cn + "_wall_a").c_str());
    const int wb = mj_name2id(model_, mjOBJ_GEOM, (cn + "_wall_b").c_str());
    if (wa < 0 || wb < 0) continue;
    // Gap and height from the built walls (geom_pos/size are in the constraint body frame).
    const double gap = std::abs(model_->geom_pos[3 * wb] - model_->geom_pos[3 * wa]) -
                       model_->geom_size[3 * wa] - model_->geom_size[3 * wb];
    const double height = 2.0 * model_->geom_size[3 * wa + 2];
    const Vector3 origin(data_->xpos + 3 * b);
    Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(data_->xmat + 9 * b);
    for (int i = 0; i + 1 < centre.rows(); ++i) {
      const Vector3 p0 = R.transpose() * (centre.row(i).transpose() - origin);
      const Vector3 p1 = R.transpose() * (centre.row(i + 1).transpose() - origin);
      if ((p0.y() > 0) == (p1.y() > 0)) continue;  // does not cross the mid cross-section
      const double t = p0.y() / (p0.y() - p1.y());
      const Vector3 p = p0 + t * (p1 - p0);
      if (std::abs(p.x()) < 0.5 * gap && p.z() > 0 && p.z() < height) {
        status[c] = true;
        break;
      }
    }
  }
  return status;
}

Vector7 Simulator::testbed_pose() const {
  if (testbed_body_ < 0) throw ParameterError("the model has no body 'testbed'");
  const Pose t = pose_from(data_->xpos + 3 * testbed_body_, data_->xquat + 4 * testbed_body_);
  return relative(base_world(), t).to_vector();
}

Vector7 Simulator::constraint_pose(int i, Frame frame) const {
  if (i < 0 || i >= static_cast<int>(constraint_bodies_.size())) {
    throw ParameterError("constraint index must be in [0, " + std::to_string(constraint_bodies_.size()) +
                         "), got " + std::to_string(i));
  }
  const int b = constraint_bodies_[i];
  const Pose c = pose_from(data_->xpos + 3 * b, data_->xquat + 4 * b);
  return (frame == Frame::World ? c : relative(base_world(), c)).to_vector();
}

}  // namespace dlomimic::sim
