#pragma once
// Automated plan extraction, first step (paper Sec. III-B): the demonstration's grasp-point series
// Y_l, Y_r and end-effector positions are segmented into the combined states s = (s_l, s_r) of
// S = {G, S, M, I}^2. The paper's flowchart (Fig. 3) and state machine (Fig. 2) are not in its
// text; this implements the rule of docs/plan_extraction.md, which reproduces the paper's
// extracted sequence S = (I_l I_r, G_l I_r, S_l G_r, I_l M_r, I_l I_r, I_l G_r, G_l S_r, S_l G_r,
// I_l M_r, I_l I_r). Set-up path: allocates, throws ParameterError on bad input.
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace dlomimic {

//! The four control primitives of one arm (paper Sec. III).
enum class Primitive {
  Grasp,       //!< G: vision-guided approach and grasp (ends with the gripper closing)
  Support,     //!< S: hold the tube still while the other arm grasps
  Manipulate,  //!< M: haptic primitive tracking the demonstrated pose/wrench chunk
  Idle,        //!< I: move to / hold the rest pose, not holding the tube
};

//! The primitive's letter: 'G', 'S', 'M' or 'I'.
char to_letter(Primitive primitive);

//! Parses "G" / "S" / "M" / "I"; anything else throws ParameterError listing the valid letters.
Primitive primitive_from_letter(const std::string& letter);

//! Parameters of the segmentation rule.
struct SegmentationParams {
  //! Debouncing and folding time [s]: a grasp/release flip of y shorter than this is ignored
  //! (gripper chatter on contact), a pause in the motion shorter than this does not end the
  //! motion, and a segment shorter than this is folded into a neighbour. 0.2 s is well below the
  //! duration of any real grasp, support or manipulation phase (seconds) and well above contact
  //! chatter (a few ms). Must be finite and >= 0 (0 disables debouncing and folding).
  double min_duration = 0.2;
  //! End-effector speed above which an arm counts as moving [m/s], for "the start of the last
  //! continuous motion before a close". 0.02 m/s separates a teleoperated approach (0.05 to
  //! 0.3 m/s) from a hand held still (drift below 0.01 m/s). Must be finite and > 0.
  double speed_threshold = 0.02;

  //! Throws ParameterError naming the field and the value if a field is out of range.
  void validate() const;
};

//! One segment of constant combined state, [start, end] in the demonstration's time.
struct Segment {
  double start = 0.0;                   //!< start time [s]
  double end = 0.0;                     //!< end time [s] (= start of the next segment)
  Primitive left = Primitive::Idle;     //!< state of the left arm s_l
  Primitive right = Primitive::Idle;    //!< state of the right arm s_r
};

//! Positions of one end-effector over time (T, 3) [m], row-major like a NumPy (T, 3) array.
using PositionSeries = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

//! Segments a demonstration into combined states.
//! t (T,) strictly increasing [s]; y_left, y_right (T,) grasp points (arc length [m], 0 = not
//! grasped, >= 0); pos_left, pos_right (T, 3) end-effector positions [m]. T >= 2, all finite.
//! Returns the segments in time order; they cover [t[0], t[T-1]] without gaps or overlaps, equal
//! consecutive states are merged, and every transition is admissible. Throws ParameterError on
//! bad input (naming the array and the sample) and on an inadmissible demonstration (naming the
//! time and the transition).
std::vector<Segment> segment(const Eigen::Ref<const Eigen::VectorXd>& t,
                             const Eigen::Ref<const Eigen::VectorXd>& y_left,
                             const Eigen::Ref<const Eigen::VectorXd>& y_right,
                             const Eigen::Ref<const PositionSeries>& pos_left,
                             const Eigen::Ref<const PositionSeries>& pos_right,
                             const SegmentationParams& params = SegmentationParams{});

//! The combined states the rule can produce: I_l I_r, G_l I_r, I_l G_r, S_l G_r, G_l S_r,
//! M_l I_r, I_l M_r (one arm at a time grasps or manipulates; the paper's assumption).
bool is_admissible_state(Primitive left, Primitive right);

//! The edges of the combined state machine (docs/plan_extraction.md):
//!   I I -> G I, I G           (an approach starts)
//!   G I -> S G, M I           (left closed; next the right grasps, or the left manipulates)
//!   I G -> G S, I M           (mirror)
//!   S G -> I M, G S, M I      (after the hand-over one arm is left holding)
//!   G S -> M I, S G, I M      (mirror)
//!   M I -> I I, G I, I G      (left released after manipulating)
//!   I M -> I I, G I, I G      (mirror)
bool is_admissible_transition(Primitive left_from, Primitive right_from, Primitive left_to,
                              Primitive right_to);

//! Every admissible transition as ("SG", "IM") pairs of two-letter states (left letter first).
std::vector<std::pair<std::string, std::string>> admissible_transitions();

//! "S_l G_r".
std::string state_name(Primitive left, Primitive right);

}  // namespace dlomimic
