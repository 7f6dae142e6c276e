#pragma once
// A demonstrated reference: poses (T, 7) and wrenches (T, 6) sampled every dt, read at a
// fractional index tau (linear for positions and wrenches, slerp for quaternions, clamped).
#include <cstddef>

#include "dlomimic/error.hpp"
#include "dlomimic/math/pose.hpp"

namespace dlomimic {

class Trajectory {
 public:
  using Poses = Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>;    //!< (T, 7)
  using Wrenches = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>; //!< (T, 6)

  //! Tolerance on |q| - 1 within which a quaternion is normalised; beyond it is rejected.
  static constexpr double kQuaternionTolerance = 1e-3;

  //! Throws ParameterError (naming the row and what is wrong) unless poses is (T, 7) and wrenches
  //! (T, 6) with T >= 1, every value is finite, every quaternion has unit norm within
  //! kQuaternionTolerance (it is then normalised), and dt > 0 [s].
  Trajectory(const Eigen::MatrixXd& poses, const Eigen::MatrixXd& wrenches, double dt);

  //! Pose and wrench at fractional index tau [samples], clamped to [0, T-1]. InvalidInput (outputs
  //! untouched) if tau is not finite. Never allocates.
  Status sample(double tau, Vector7& pose, Vector6& wrench) const;

  //! Rows [start, stop) as a new trajectory (throws ParameterError unless start < stop <= T).
  Trajectory slice(std::size_t start, std::size_t stop) const;

  std::size_t size() const { return static_cast<std::size_t>(poses_.rows()); }  //!< T
  double dt() const { return dt_; }                                             //!< [s]
  //! (T - 1) dt [s]: time from the first to the last sample.
  double duration() const { return static_cast<double>(size() - 1) * dt_; }
  //! Last valid index T - 1 [samples].
  double last_index() const { return static_cast<double>(size() - 1); }
  const Poses& poses() const { return poses_; }
  const Wrenches& wrenches() const { return wrenches_; }

 private:
  Poses poses_;
  Wrenches wrenches_;
  double dt_;
};

}  // namespace dlomimic
