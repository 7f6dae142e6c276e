#pragma once
// A preallocated block of recorded 1 kHz samples: every stream of robot/recorded_streams.hpp (the
// demonstration schema), optionally followed by the execution's `step`. The teleoperation loop,
// the open-loop replay and the TaskRunner fill one row per control cycle; Python hands a full
// block to DemonstrationWriter.append_block, so no Python code runs per sample.
#include <Eigen/Core>
#include <vector>

#include "dlomimic/robot/recorded_streams.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic {

using RowMatrix7 = Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>;  //!< (n, 7) poses
using RowMatrix6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;  //!< (n, 6) wrenches

class RecordingBlock {
 public:
  //! One stream's rows: (capacity, columns), a (T,) series as one column.
  using Stream = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  //! `capacity` rows [samples] of every stream of kRecordedStreams, and of kStepStream if
  //! `with_step`. ParameterError for capacity < 1.
  explicit RecordingBlock(int capacity = 1000, bool with_step = false);

  int capacity() const { return capacity_; }  //!< rows per stream [samples]
  int size() const { return size_; }          //!< valid rows [samples]
  void clear() { size_ = 0; }
  //! Writes row size() from the robot's current state (and `step`, if the block has that stream)
  //! and increments size(). False (nothing written) when the block is full. Never allocates.
  bool record(const RobotInterface& robot, const Vector7& base_pose, int step = 0);

  //! Number of streams: kRecordedStreamCount, + 1 with the step stream.
  int stream_count() const { return static_cast<int>(streams_.size()); }
  //! The spec of stream i (kRecordedStreams[i], or kStepStream last).
  const StreamSpec& spec(int i) const;
  //! The rows of stream i, valid in [0, size()).
  const Stream& stream(int i) const { return streams_[static_cast<std::size_t>(i)]; }
  //! The rows of the stream named `name` ("left/pose"); ParameterError naming it if there is none.
  const Stream& stream(const char* name) const;

 private:
  int capacity_;
  int size_ = 0;
  std::vector<Stream> streams_;
};

}  // namespace dlomimic
