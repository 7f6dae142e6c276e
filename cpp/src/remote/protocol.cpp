#include "dlomimic/remote/protocol.hpp"

#include <algorithm>
#include <cstring>

namespace dlomimic::remote {

// The wire is little-endian and the fields are copied as they are in memory.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the robot protocol needs a little-endian host");

namespace {

template <class T>
void put(std::uint8_t*& p, const T& value) {
  std::memcpy(p, &value, sizeof value);
  p += sizeof value;
}
template <class T>
T get(const std::uint8_t*& p) {
  T value;
  std::memcpy(&value, p, sizeof value);
  p += sizeof value;
  return value;
}
template <class V>
void put_vector(std::uint8_t*& p, const V& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) put<double>(p, v[i]);
}
template <class V>
void get_vector(const std::uint8_t*& p, V& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = get<double>(p);
}

}  // namespace

void pack_header(const Header& header, std::uint8_t* out) {
  std::memcpy(out, kMagic.data(), kMagic.size());
  std::uint8_t* p = out + kMagic.size();
  put<std::uint16_t>(p, header.version);
  put<std::uint16_t>(p, static_cast<std::uint16_t>(header.type));
  put<std::uint64_t>(p, header.session);
  put<std::uint64_t>(p, header.cycle);
}

bool unpack_header(const std::uint8_t* in, std::size_t size, Header& header) {
  if (size < kHeaderSize || std::memcmp(in, kMagic.data(), kMagic.size()) != 0) return false;
  const std::uint8_t* p = in + kMagic.size();
  header.version = get<std::uint16_t>(p);
  header.type = static_cast<MessageType>(get<std::uint16_t>(p));
  header.session = get<std::uint64_t>(p);
  header.cycle = get<std::uint64_t>(p);
  return true;
}

void pack_commands(const Commands& commands, std::uint8_t* out) {
  for (std::size_t a = 0; a < 2; ++a) {
    put_vector(out, commands.pose[a]);
    put<double>(out, commands.gripper[a]);
  }
}

void unpack_commands(const std::uint8_t* in, Commands& commands) {
  for (std::size_t a = 0; a < 2; ++a) {
    get_vector(in, commands.pose[a]);
    commands.gripper[a] = get<double>(in);
  }
}

std::size_t pack_state(const StateReply& state, std::uint8_t* out) {
  std::uint8_t* p = out;
  const std::size_t text = std::min(state.fault.size(), kMaxFaultText);
  put<std::int32_t>(p, static_cast<std::int32_t>(state.status));
  put<std::uint32_t>(p, static_cast<std::uint32_t>(text));
  put<double>(p, state.time);
  put<double>(p, state.server_step_s);
  for (const ArmState& s : state.arms) {
    put_vector(p, s.pose);
    put_vector(p, s.wrench);
    put_vector(p, s.q);
    put_vector(p, s.qd);
    put<double>(p, s.gripper_opening);
    put<double>(p, s.gripper_command);
    put<double>(p, s.grasp_point);
  }
  put_vector(p, state.testbed);
  std::memcpy(p, state.fault.data(), text);
  return kStateFixedSize + text;
}

bool unpack_state(const std::uint8_t* in, std::size_t size, StateReply& state) {
  if (size < kStateFixedSize) return false;
  const std::uint8_t* p = in;
  const auto status = get<std::int32_t>(p);
  const auto text = get<std::uint32_t>(p);
  if (size != kStateFixedSize + text || text > kMaxFaultText) return false;
  if (status < static_cast<std::int32_t>(Status::Ok) || status > static_cast<std::int32_t>(Status::PhysicsError)) {
    return false;
  }
  state.status = static_cast<Status>(status);
  state.time = get<double>(p);
  state.server_step_s = get<double>(p);
  for (ArmState& s : state.arms) {
    get_vector(p, s.pose);
    get_vector(p, s.wrench);
    get_vector(p, s.q);
    get_vector(p, s.qd);
    s.gripper_opening = get<double>(p);
    s.gripper_command = get<double>(p);
    s.grasp_point = get<double>(p);
  }
  get_vector(p, state.testbed);
  state.fault.assign(reinterpret_cast<const char*>(p), text);  // within capacity: no allocation
  return true;
}

void read_robot(const RobotInterface& robot, StateReply& state) {
  state.time = robot.time();
  for (Arm arm : kArms) state.arms[static_cast<std::size_t>(arm)] = robot.state(arm);
  state.testbed = robot.testbed_pose_estimate();
  state.fault.assign(robot.fault(), 0, std::min(robot.fault().size(), kMaxFaultText));
}

}  // namespace dlomimic::remote
