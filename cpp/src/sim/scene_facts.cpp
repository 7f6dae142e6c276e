#include "dlomimic/sim/scene_facts.hpp"

#include <cmath>

namespace dlomimic::sim {

SceneFacts scene_facts(const Simulator& sim) {
  const mjModel* m = sim.model();
  SceneFacts f;
  f.timestep = m->opt.timestep;
  f.tube_segments = sim.tube_segments();
  f.tube_length = sim.tube_segments() * sim.tube_segment_length();
  for (int i = 0; i < f.tube_segments; ++i) {
    const int b = mj_name2id(m, mjOBJ_BODY, ("tube/seg" + std::to_string(i)).c_str());
    f.tube_mass += m->body_mass[b];
    if (i == 0) {
      const int g = mj_name2id(m, mjOBJ_GEOM, "tube/seg0");
      if (g >= 0) f.tube_radius = m->geom_size[3 * g];
    }
  }
  const int j1 = mj_name2id(m, mjOBJ_JOINT, "tube/joint1");
  if (j1 >= 0) {
    f.tube_bending_stiffness = m->jnt_stiffness[j1] * sim.tube_segment_length();
    f.tube_joint_damping = m->dof_damping[m->jnt_dofadr[j1]];
  }
  for (int i = 1;; ++i) {
    const std::string cn = "testbed/c" + std::to_string(i);
    const int wa = mj_name2id(m, mjOBJ_GEOM, (cn + "_wall_a").c_str());
    const int wb = mj_name2id(m, mjOBJ_GEOM, (cn + "_wall_b").c_str());
    if (wa < 0 || wb < 0) break;
    ConstraintFacts c;
    c.name = "c" + std::to_string(i);
    c.wall_length = 2.0 * m->geom_size[3 * wa + 1];
    c.wall_height = 2.0 * m->geom_size[3 * wa + 2];
    c.wall_gap = std::abs(m->geom_pos[3 * wb] - m->geom_pos[3 * wa]) - m->geom_size[3 * wa] -
                 m->geom_size[3 * wb];
    c.pose_world = sim.constraint_pose(i - 1, Frame::World);
    c.pose_base = sim.constraint_pose(i - 1, Frame::Base);
    f.constraints.push_back(c);
  }
  for (Arm arm : kArms) {
    int n = 0;
    while (mj_name2id(m, mjOBJ_JOINT, (std::string(to_string(arm)) + "/joint" + std::to_string(n + 1)).c_str()) >= 0) ++n;
    f.arm_dof[static_cast<int>(arm)] = n;
  }
  const int cam = mj_name2id(m, mjOBJ_CAMERA, "head");
  if (cam >= 0) f.camera = camera_intrinsics(m->vis.global.offwidth, m->vis.global.offheight, m->cam_fovy[cam]);
  const double seg = sim.tube_segment_length();
  for (int k = 0;; ++k) {
    const int ga = mj_name2id(m, mjOBJ_GEOM, ("tube/marker" + std::to_string(k) + "_a").c_str());
    const int gb = mj_name2id(m, mjOBJ_GEOM, ("tube/marker" + std::to_string(k) + "_b").c_str());
    if (ga < 0 || gb < 0) break;
    double arc = 0.0;
    for (int g : {ga, gb}) {
      const char* body = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[g]);
      const int segment = std::stoi(std::string(body).substr(std::string("tube/seg").size()));
      arc += 0.5 * (segment * seg + m->geom_pos[3 * g]);
    }
    f.marker_arc_lengths.push_back(arc);
  }
  return f;
}

}  // namespace dlomimic::sim
