#pragma once
// The task plan the runner executes (paper Sec. III-B: "the sequence S is used to determine the
// next control primitive"): the combined states of the demonstration in order, each with both
// arms' primitives, and the demonstrated reference chunks P_i of the Manipulate primitives. Built in
// Python by dlomimic.to_task_plan (task_plan.py) or by hand.
//
// Each primitive kind has its own spec with only its fields; an arm's primitive in a combined state
// is one of them (PrimitiveSpec, a std::variant). The runner tells the kinds apart in one place
// (TaskRunner::start_primitive).
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "dlomimic/control/trajectory.hpp"
#include "dlomimic/planning/segmentation.hpp"

namespace dlomimic {

//! G: look (vision), approach, close, verify; optionally carry the tube as demonstrated.
struct GraspSpec {
  static constexpr Primitive kind = Primitive::Grasp;
  //! The demonstrated grasp pose at closing [x y z qw qx qy qz], base frame [m]: its rotation is the
  //! reference R'_E of grasp_orientation, its position picks the marker among same-coloured ones.
  Vector7 grasp_pose = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();
  double arc_length = 0.0;  //!< arc length of the tube to grasp (the marker) [m], > 0
  //! The demonstrated pose at the END of the grasp state (after the close the grasping arm may
  //! carry the tube while the other still supports it, the hand-over). After the verified grasp
  //! the arm repeats the displacement grasp_pose -> carry_to relative to the vision-based grasp
  //! pose: position + (carry_to - grasp_pose), rotation R_end R_grasp^T applied to the grasp
  //! rotation. Unset: no carry.
  std::optional<Vector7> carry_to;
};

//! A demonstrated motion of an arm within a state: its pose at the start and at the end [x y z qw
//! qx qy qz], base frame [m]. The runner repeats the displacement start -> end.
struct DemonstratedMotion {
  Vector7 start = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();
  Vector7 end = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();
};

//! S: hold the tube while the other arm grasps; optionally first repeat the demonstrated support
//! motion (presenting the tube). Unset: hold the pose the arm has when the state begins.
struct SupportSpec {
  static constexpr Primitive kind = Primitive::Support;
  std::optional<DemonstratedMotion> motion;
};

//! M: the haptic primitive tracking reference chunk P_i.
struct ManipulateSpec {
  static constexpr Primitive kind = Primitive::Manipulate;
  int chunk = -1;  //!< index of the reference chunk in TaskPlan::chunks
};

//! I: release, back off and move to the rest pose.
struct IdleSpec {
  static constexpr Primitive kind = Primitive::Idle;
  Vector7 rest = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();  //!< [x y z qw qx qy qz], base frame [m]
};

//! One arm's primitive within a combined state.
using PrimitiveSpec = std::variant<GraspSpec, SupportSpec, ManipulateSpec, IdleSpec>;

//! G, S, M or I of a spec.
inline Primitive kind_of(const PrimitiveSpec& spec) {
  return std::visit([](const auto& s) { return s.kind; }, spec);
}

//! One combined state s = (s_l, s_r) with the demonstration's time span.
struct TaskStep {
  double start = 0.0;  //!< start in the demonstration [s]
  double end = 0.0;    //!< end in the demonstration [s]
  PrimitiveSpec left;
  PrimitiveSpec right;
};

struct TaskPlan {
  std::vector<TaskStep> steps;       //!< combined states in execution order
  std::vector<Trajectory> chunks;    //!< reference chunks P_i (poses, wrenches, dt)

  //! Throws ParameterError naming the step and arm: an empty plan, an inadmissible combined state
  //! or transition (segmentation.hpp), an M without a valid chunk, a non-finite or non-unit pose,
  //! a non-positive arc length for a G.
  void validate() const;
};

}  // namespace dlomimic
