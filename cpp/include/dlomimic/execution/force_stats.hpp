#pragma once
// The measured forces of an execution, from every recorded cycle (the robot's state after the
// cycle's step, i.e. what the recording holds):
//   - the peak |f| (force part of ArmState::wrench) per arm and primitive kind, the kind being the
//     arm's primitive in the combined state the cycle ran in (its look and present stages too);
//   - the peak internal force while both hands hold the tube, the component of the two hands'
//     forces along the line between them:
//         f_int = -0.5 (f_l - f_r) . u,   u = (p_l - p_r) / |p_l - p_r|
//     with f the external force ON each hand (ArmState::wrench) and p the hands' positions (the
//     end-effector points, a fixed 2 cm from the grasped tube's axis). The minus sign turns the
//     forces on the hands into the forces the hands apply to the tube (0.5 (f'_l - f'_r) . u with
//     f' = -f): positive = the hands pull the tube apart (tension), negative = they push it
//     together (compression). A hand holds the tube in a Grasp after its verified close (lift /
//     carry), in a Support and in a Manipulate.
// record() never allocates and never throws.
#include <array>
#include <limits>

#include "dlomimic/planning/segmentation.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

//! f_int [N] of two hands (see above); NaN if the hands are less than 1 mm apart.
double internal_force(const ArmState& left, const ArmState& right);

class ForceStats {
 public:
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

  //! One recorded cycle at robot time t [s] in combined state `step`, the arms in `kinds` (left,
  //! right), `holding` both hands on the tube.
  void record(const ArmState& left, const ArmState& right, const std::array<Primitive, 2>& kinds,
              bool holding, double t, int step);

  //! Peak |f| of `arm` in primitive kind `kind` [N]; NaN if the arm never ran that kind.
  double peak(Arm arm, Primitive kind) const {
    return peak_[static_cast<std::size_t>(arm)][static_cast<std::size_t>(kind)];
  }
  //! f_int at the cycle of the largest |f_int| [N] (signed); NaN if both hands never held the tube.
  double internal_peak() const { return internal_peak_; }
  double internal_peak_time() const { return internal_peak_time_; }  //!< [s] (NaN: none)
  int internal_peak_step() const { return internal_peak_step_; }     //!< combined state (-1: none)

 private:
  std::array<std::array<double, 4>, 2> peak_{{{kNone, kNone, kNone, kNone}, {kNone, kNone, kNone, kNone}}};
  double internal_peak_ = kNone;
  double internal_peak_time_ = kNone;
  int internal_peak_step_ = -1;
};

}  // namespace dlomimic
