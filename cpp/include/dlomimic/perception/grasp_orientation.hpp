#pragma once
// Grasp orientation of Sec. IV-A-5: the markers only give the tube axis n, so the grasp rotation
// (columns n s a, base frame) is chosen as close as possible to the recorded reference grasp
// R_ref = (n' s' a'):  s = (s' - (s'.n) n)/|s' - (s'.n) n|,  a = n x s.
//  - n is first flipped when n.n' < 0 (the marker axis has no sign; keep the reference's sense).
//  - "Closest": s is the unit vector orthogonal to n with the smallest angle to s' (the gripper's
//    closing direction changes least, i.e. no added torsion). This is also the geodesically
//    closest rotation with first column n when n lies in the (n', s') or (n', a') plane, not in
//    general.
//  - Degenerate case s' || n (|s' - (s'.n) n| < kDegenerateTolerance): every s orthogonal to n is
//    equally close to s'; we keep the reference approach axis, a = a' (a' is orthogonal to n here)
//    and s = a' x n.
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

inline constexpr double kGraspDegenerateTolerance = 1e-6;

//! Throws ParameterError unless R_ref is a rotation (orthonormal within 1e-6, det +1) and n is
//! finite and non-zero (it is normalised).
Matrix3 grasp_orientation(const Matrix3& R_ref, const Vector3& n);

}  // namespace dlomimic
