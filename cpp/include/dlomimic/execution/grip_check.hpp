#pragma once
// Grasp checks without contact sensing. A robot that cannot measure where along the tube its fingers
// are reports ArmState::grasp_point = NaN; the Grasp verification and the Support's loss detection
// then judge the grip by the gripper opening alone: closed on something about the tube's diameter
// (|opening - tube_diameter| <= opening_tolerance) means holding the tube; fully closed (nothing
// between the fingers) or still open means not. Where along the tube it holds cannot be checked
// this way: the grasp pose from vision decides it.
//
// Default tolerance (documented choice, the paper is silent): 0.01 m, a quarter of the paper's 0.04 m
// tube. It tells the three cases of the PG70-like gripper apart by wide margins: holding the tube
// 0.036-0.040 m (the silicone gives a little under the grip force), fully closed 0 m, open 0.07 m.
#include <cmath>

#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

struct GripCheck {
  double tube_diameter = 0.04;      //!< outer diameter of the tube [m] (paper: 2 x 0.02 m)
  double opening_tolerance = 0.01;  //!< admissible |gripper opening - tube_diameter| [m]

  //! True if a closed gripper with this opening [m] holds the tube. Per cycle, never throws.
  bool holding(double gripper_opening) const {
    return std::isfinite(gripper_opening) &&
           std::abs(gripper_opening - tube_diameter) <= opening_tolerance;
  }
  //! True if the hand of `state` holds the tube by what it measures: the grasp point (> 0), or
  //! without contact sensing (grasp point NaN) the gripper opening. Per cycle, never throws.
  bool holds(const ArmState& state) const {
    return std::isnan(state.grasp_point) ? holding(state.gripper_opening) : state.grasp_point > 0.0;
  }
  //! Throws ParameterError naming the field and value unless tube_diameter > 0 and
  //! 0 < opening_tolerance < tube_diameter (else a fully closed gripper would pass).
  void validate(const char* owner) const;
};

}  // namespace dlomimic
