#pragma once
// A low-rate log of the simulator's state for re-rendering a recording: at a fixed rate, the
// generalized positions mjData.qpos (arms, fingers, tube) and the base offset (the base is moved
// in the model, not by a joint: Simulator::set_base_offset). That is everything the picture
// depends on: the testbed is fixed in the world, nothing else moves. Velocities are not kept: the
// log reproduces what the scene looks like, not its dynamics (Simulator::save() does that).
//
// Storage is preallocated at construction (`capacity` samples); offer() never allocates or throws.
// The owner drains it (take: copy out, clear) at least every capacity / rate_hz seconds of
// simulated time; a sample offered to a full log is counted in dropped(), never written over.
#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace dlomimic::sim {

//! Row-major (K, nq) positions, one sample per row.
using StateRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class StateLog {
 public:
  //! Default sampling rate [Hz]: 25 Hz is a whole number of 1 ms physics steps (every 40th step),
  //! a video frame rate (PAL), and keeps the log at about 3 % of a recording's 1 kHz streams.
  static constexpr double kDefaultRateHz = 25.0;

  //! A log of `nq` positions per sample at `rate_hz` [Hz], room for `capacity` samples. Throws
  //! ParameterError for nq < 1, a rate that is not finite and > 0, or capacity < 1.
  StateLog(int nq, double rate_hz, int capacity);

  //! The next sample is due at simulated time `time` [s] (the first offer at or after it).
  void schedule(double time) { next_time_ = time; }
  //! Stores (time [s], qpos (nq,), base_offset [dx m, dy m, dyaw rad]) if `time` has reached the
  //! next sample time, then schedules the one after (1 / rate_hz later; after a jump in time, from
  //! `time`). Never allocates or throws.
  void offer(double time, const double* qpos, const std::array<double, 3>& base_offset);

  int nq() const { return static_cast<int>(qpos_.cols()); }  //!< positions per sample [-]
  double rate_hz() const { return rate_hz_; }                //!< sampling rate [Hz]
  int capacity() const { return static_cast<int>(time_.size()); }  //!< samples it can hold [-]
  int size() const { return size_; }                          //!< samples held [-]
  std::int64_t dropped() const { return dropped_; }           //!< samples lost to a full log [-]
  //! The held samples' times (size(),) [s], positions (size(), nq), base offsets (size(), 3).
  Eigen::VectorXd times() const { return time_.head(size_); }
  StateRows qpos() const { return qpos_.topRows(size_); }
  StateRows base_offsets() const { return base_offset_.topRows(size_); }
  //! Forgets the held samples (the schedule and the dropped count stay).
  void clear() { size_ = 0; }

 private:
  double rate_hz_;
  double period_;             // 1 / rate_hz [s]
  double next_time_ = 0.0;    // [s]
  int size_ = 0;
  std::int64_t dropped_ = 0;
  Eigen::VectorXd time_;      // (capacity,) [s]
  StateRows qpos_;            // (capacity, nq)
  StateRows base_offset_;     // (capacity, 3) [m, m, rad]
};

}  // namespace dlomimic::sim
