#pragma once
// The recorded 1 kHz streams of the demonstration schema (docs/demonstration_format.md), defined
// once: RecordingBlock fills them, TaskRunner records them (plus `step`), Python's
// dlomimic.recording.schema.STREAMS is derived from them through dlomimic._core.recording_streams().
// Poses are [x y z qw qx qy qz] and wrenches [fx fy fz tx ty tz] (math/pose.hpp).
namespace dlomimic {

//! One recorded stream: an HDF5 dataset of T rows.
struct StreamSpec {
  const char* name;  //!< dataset path, e.g. "left/pose"
  int columns;       //!< 0: a (T,) series; else (T, columns)
  const char* unit;  //!< unit of the values
};

//! Every stream of a demonstration, in the order RecordingBlock::record writes them: `t`, the six
//! streams of the left arm (ArmState's pose, wrench, gripper_opening, gripper_command,
//! grasp_point, q), the same for the right arm, then the base and testbed poses.
inline constexpr StreamSpec kRecordedStreams[] = {
    {"t", 0, "s"},
    {"left/pose", 7, "m, unit quaternion"},
    {"left/wrench", 6, "N, Nm"},
    {"left/gripper", 0, "m"},
    {"left/gripper_command", 0, "N"},
    {"left/grasp_point", 0, "m"},
    {"left/joint_positions", 7, "rad"},
    {"right/pose", 7, "m, unit quaternion"},
    {"right/wrench", 6, "N, Nm"},
    {"right/gripper", 0, "m"},
    {"right/gripper_command", 0, "N"},
    {"right/grasp_point", 0, "m"},
    {"right/joint_positions", 7, "rad"},
    {"base_pose", 7, "m, unit quaternion"},
    {"testbed_pose", 7, "m, unit quaternion"},
};
inline constexpr int kRecordedStreamCount = static_cast<int>(sizeof kRecordedStreams / sizeof kRecordedStreams[0]);

//! The stream an execution records after the demonstration's: the index of the combined state.
inline constexpr StreamSpec kStepStream = {"step", 0, "-"};

}  // namespace dlomimic
