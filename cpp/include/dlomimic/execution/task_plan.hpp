#pragma once
// The task plan the runner executes (paper Sec. III-B: "the sequence S is used to determine the
// next control primitive"): the combined states of the demonstration in order, each with the
// parameters of both arms' primitives, and the demonstrated reference chunks P_i of the
// Manipulate primitives. Built in Python by dlomimic.extract_plan (plan.py) or by hand.
#include <string>
#include <vector>

#include "dlomimic/control/trajectory.hpp"
#include "dlomimic/planning/segmentation.hpp"

namespace dlomimic {

//! One arm's primitive within a combined state.
struct PrimitiveSpec {
  Primitive kind = Primitive::Idle;  //!< G, S, M or I
  //! I: the rest pose; G: the demonstrated grasp pose at closing (its rotation is the reference
  //! R'_E of grasp_orientation); S, M: unused. [x y z qw qx qy qz], base frame [m]
  Vector7 setpoint = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();
  double arc_length = 0.0;  //!< G: arc length of the tube to grasp (the marker) [m]
  int chunk = -1;           //!< M: index of the reference chunk in TaskPlan::chunks
  double lift = 0.0;        //!< G: lift after closing, base +z [m]
  //! G: the demonstrated pose at the END of the grasp state (after the close the grasping arm may
  //! carry the tube while the other still supports it, the hand-over). After the verified grasp
  //! the arm repeats that displacement relative to the vision-based grasp pose: position
  //! + (end - setpoint), rotation R_end R_setpoint^T applied to the grasp rotation. Equal to
  //! `setpoint` (the default: the identity quaternion at the origin means "unset") = no carry.
  Vector7 carry_to = (Vector7() << 0, 0, 0, 1, 0, 0, 0).finished();
  bool carry = false;       //!< G, S: whether carry_to is used (S: the demonstrated support
                            //!< motion from `setpoint` (start of S) to carry_to (its end))
};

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
  //! or transition (segmentation.hpp), an M without a valid chunk, a non-finite or non-unit
  //! set-point, a negative arc length for a G.
  void validate() const;
};

}  // namespace dlomimic
