#include "dlomimic/sim/state_log.hpp"

#include <cmath>

#include "validate.hpp"

namespace dlomimic::sim {

StateLog::StateLog(int nq, double rate_hz, int capacity) : rate_hz_(rate_hz) {
  require::that(nq >= 1, "StateLog: nq", nq, ">= 1");
  require::positive("StateLog: rate_hz", rate_hz, " Hz");
  require::that(capacity >= 1, "StateLog: capacity", capacity, ">= 1 samples");
  period_ = 1.0 / rate_hz;
  time_.resize(capacity);
  qpos_.resize(capacity, nq);
  base_offset_.resize(capacity, 3);
}

void StateLog::offer(double time, const double* qpos, const std::array<double, 3>& base_offset) {
  // A sample is due within a nanosecond of its time: the physics clock sums 1 ms steps, so the
  // 40th step after 0.04 s reads 0.04 up to rounding.
  if (time + 1e-9 < next_time_) return;
  next_time_ += period_;
  if (next_time_ <= time) next_time_ = time + period_;  // the clock jumped (a reset, a restore)
  if (size_ == time_.size()) {
    ++dropped_;
    return;
  }
  time_[size_] = time;
  qpos_.row(size_) = Eigen::Map<const Eigen::RowVectorXd>(qpos, qpos_.cols());
  base_offset_.row(size_) << base_offset[0], base_offset[1], base_offset[2];
  ++size_;
}

}  // namespace dlomimic::sim
