#include "dlomimic/control/trajectory.hpp"

#include <cmath>
#include <sstream>

#include "dlomimic/math/so3.hpp"

namespace dlomimic {
namespace {

std::string shape(const Eigen::MatrixXd& m) {
  return "(" + std::to_string(m.rows()) + ", " + std::to_string(m.cols()) + ")";
}

}  // namespace

Trajectory::Trajectory(const Eigen::MatrixXd& poses, const Eigen::MatrixXd& wrenches, double dt)
    : dt_(dt) {
  if (poses.cols() != 7 || poses.rows() < 1) {
    throw ParameterError("Trajectory.poses must have shape (T, 7) with T >= 1, got " + shape(poses));
  }
  if (wrenches.cols() != 6 || wrenches.rows() != poses.rows()) {
    throw ParameterError("Trajectory.wrenches must have shape (T, 6) = (" +
                         std::to_string(poses.rows()) + ", 6) like poses, got " + shape(wrenches));
  }
  if (!std::isfinite(dt) || dt <= 0.0) {
    std::ostringstream message;
    message << "Trajectory.dt must be > 0 [s], got " << dt;
    throw ParameterError(message.str());
  }
  poses_ = poses;
  wrenches_ = wrenches;
  for (Eigen::Index row = 0; row < poses_.rows(); ++row) {
    for (Eigen::Index col = 0; col < 7; ++col) {
      if (!std::isfinite(poses_(row, col))) {
        std::ostringstream message;
        message << "Trajectory.poses row " << row << " column " << col << " is not finite: "
                << poses_(row, col);
        throw ParameterError(message.str());
      }
    }
    for (Eigen::Index col = 0; col < 6; ++col) {
      if (!std::isfinite(wrenches_(row, col))) {
        std::ostringstream message;
        message << "Trajectory.wrenches row " << row << " column " << col << " is not finite: "
                << wrenches_(row, col);
        throw ParameterError(message.str());
      }
    }
    const double norm = poses_.row(row).tail<4>().norm();
    if (std::abs(norm - 1.0) > kQuaternionTolerance) {
      std::ostringstream message;
      message << "Trajectory.poses row " << row << ": quaternion [qw qx qy qz] has norm " << norm
              << ", expected 1 within " << kQuaternionTolerance;
      throw ParameterError(message.str());
    }
    poses_.row(row).tail<4>() /= norm;
  }
}

Status Trajectory::sample(double tau, Vector7& pose, Vector6& wrench) const {
  if (!std::isfinite(tau)) return Status::InvalidInput;
  const double clamped = std::min(std::max(tau, 0.0), last_index());
  const Eigen::Index i = std::min(static_cast<Eigen::Index>(std::floor(clamped)),
                                  static_cast<Eigen::Index>(size()) - 1);
  const Eigen::Index j = std::min(i + 1, static_cast<Eigen::Index>(size()) - 1);
  const double s = clamped - static_cast<double>(i);
  pose.head<3>() = (1.0 - s) * poses_.row(i).head<3>().transpose() +
                   s * poses_.row(j).head<3>().transpose();
  const Quaternion q0(poses_(i, 3), poses_(i, 4), poses_(i, 5), poses_(i, 6));
  const Quaternion q1(poses_(j, 3), poses_(j, 4), poses_(j, 5), poses_(j, 6));
  Quaternion q = slerp(q0, q1, s).normalized();
  // Keep the hemisphere of the samples (continuity of the components for plots and differences).
  if (q.coeffs().dot(q0.coeffs()) < 0.0) q.coeffs() = -q.coeffs();
  pose.tail<4>() << q.w(), q.x(), q.y(), q.z();
  wrench = (1.0 - s) * wrenches_.row(i).transpose() + s * wrenches_.row(j).transpose();
  return Status::Ok;
}

Trajectory Trajectory::slice(std::size_t start, std::size_t stop) const {
  if (!(start < stop && stop <= size())) {
    throw ParameterError("Trajectory.slice needs start < stop <= T = " + std::to_string(size()) +
                         ", got start=" + std::to_string(start) + ", stop=" +
                         std::to_string(stop));
  }
  const auto rows = static_cast<Eigen::Index>(stop - start);
  const auto first = static_cast<Eigen::Index>(start);
  return Trajectory(poses_.middleRows(first, rows), wrenches_.middleRows(first, rows), dt_);
}

}  // namespace dlomimic
