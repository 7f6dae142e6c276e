#include "dlomimic/teleop/recording_block.hpp"

#include <cstring>
#include <string>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic {

RecordingBlock::RecordingBlock(int capacity, bool with_step) : capacity_(capacity) {
  require::that(capacity >= 1, "RecordingBlock: capacity", capacity, ">= 1 samples");
  for (const StreamSpec& spec : kRecordedStreams) {
    streams_.emplace_back(Stream::Zero(capacity, spec.columns > 0 ? spec.columns : 1));
  }
  if (with_step) streams_.emplace_back(Stream::Zero(capacity, 1));
}

const StreamSpec& RecordingBlock::spec(int i) const {
  return i < kRecordedStreamCount ? kRecordedStreams[i] : kStepStream;
}

const RecordingBlock::Stream& RecordingBlock::stream(const char* name) const {
  for (int i = 0; i < stream_count(); ++i) {
    if (std::strcmp(spec(i).name, name) == 0) return stream(i);
  }
  throw ParameterError(std::string("RecordingBlock: no stream '") + name + "'");
}

bool RecordingBlock::record(const RobotInterface& robot, const Vector7& base_pose, int step) {
  if (size_ >= capacity_) return false;
  const Eigen::Index r = size_;
  std::size_t s = 0;  // in the order of kRecordedStreams
  streams_[s++](r, 0) = robot.time();
  for (Arm arm : kArms) {
    const ArmState& state = robot.state(arm);
    streams_[s++].row(r) = state.pose.transpose();
    streams_[s++].row(r) = state.wrench.transpose();
    streams_[s++](r, 0) = state.gripper_opening;
    streams_[s++](r, 0) = state.gripper_command;
    streams_[s++](r, 0) = state.grasp_point;
    streams_[s++].row(r) = state.q.transpose();
  }
  streams_[s++].row(r) = base_pose.transpose();
  streams_[s++].row(r) = robot.testbed_pose_estimate().transpose();
  if (s < streams_.size()) streams_[s](r, 0) = static_cast<double>(step);
  ++size_;
  return true;
}

}  // namespace dlomimic
