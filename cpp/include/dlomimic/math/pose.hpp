#pragma once
// Pose and wrench conventions of dlomimic (README, "Conventions"):
//   pose   (7,) [x y z qw qx qy qz]  position in [m], unit quaternion in MuJoCo's order (w first),
//                                    expressed in the robot base frame;
//   wrench (6,) [fx fy fz tx ty tz]  external wrench acting ON the end-effector, base frame,
//                                    in [N] and [Nm].
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dlomimic {

using Vector3 = Eigen::Vector3d;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Vector7 = Eigen::Matrix<double, 7, 1>;
using Matrix3 = Eigen::Matrix3d;
using Quaternion = Eigen::Quaterniond;

//! A pose stored as position and unit quaternion.
struct Pose {
  Vector3 position = Vector3::Zero();             //!< [m]
  Quaternion orientation = Quaternion::Identity();  //!< unit quaternion

  //! From a (7,) vector [x y z qw qx qy qz]; the quaternion is used as given (not normalised).
  static Pose from_vector(const Eigen::Ref<const Vector7>& v) {
    Pose p;
    p.position = v.head<3>();
    p.orientation = Quaternion(v[3], v[4], v[5], v[6]);
    return p;
  }

  //! To a (7,) vector [x y z qw qx qy qz].
  Vector7 to_vector() const {
    Vector7 v;
    v << position, orientation.w(), orientation.x(), orientation.y(), orientation.z();
    return v;
  }
};

}  // namespace dlomimic
