#pragma once
// The robot wire protocol (docs/robots.md, "The protocol"): small little-endian binary messages over
// ZeroMQ, one request and one reply per control cycle. The client is a DEALER socket, the server a
// ROUTER; every message starts with the same 24-byte header:
//
//   offset size  field
//   0      4     magic "DLRB"
//   4      2     version (kVersion)
//   6      2     type (MessageType)
//   8      8     session id (0 before HELLO; the server draws a new random id per session)
//   16     8     cycle counter (the STEP's cycle, 1, 2, ...; echoed by its reply; 0 otherwise)
//
// followed by the payload of its type (sizes below; every double is IEEE 754 binary64). The
// layouts are fixed: no field is optional, no text is parsed per cycle. The same functions pack
// and unpack on both sides (the C++ client, and the server's step through the binding).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic::remote {

inline constexpr std::array<char, 4> kMagic = {'D', 'L', 'R', 'B'};
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 24;

enum class MessageType : std::uint16_t {
  Hello = 1,    //!< req: header; reply: header (new session) + HelloInfo + StateBlock
  Step = 2,     //!< req: header + CommandBlock; reply: header (same session, cycle) + StateBlock
  Capture = 3,  //!< req: header; reply: header + CaptureInfo + rgb (h*w*3 uint8) + depth (h*w float32)
  Status = 4,   //!< req: header; reply: header + StatusBlock (the judge and the server's state)
  Hold = 5,     //!< req: header (session); reply: header. Both arms hold their measured pose; the session ends
  Camera = 6,   //!< req: header; reply: header + CaptureInfo (the pose of the last capture, NaN before one)
  Error = 255,  //!< reply only: header + ErrorBlock (code u32, length u32, UTF-8 text)
};

//! ErrorBlock codes.
enum class ErrorCode : std::uint32_t {
  BadVersion = 1,    //!< magic or version mismatch
  BadSession = 2,    //!< unknown or ended session (a restarted server; a hold; the server's watchdog)
  BadMessage = 3,    //!< wrong size or type
  Unavailable = 4,   //!< the server cannot do it (no camera)
};

struct Header {
  std::uint16_t version = kVersion;
  MessageType type = MessageType::Error;
  std::uint64_t session = 0;
  std::uint64_t cycle = 0;
};

//! Doubles of one ArmState on the wire: pose 7, wrench 6, q 7, qd 7, gripper_opening,
//! gripper_command, grasp_point.
inline constexpr std::size_t kArmDoubles = 30;
//! CommandBlock: per arm (left, right) pose 7 + gripper force 1.
inline constexpr std::size_t kCommandDoubles = 16;
inline constexpr std::size_t kCommandSize = kCommandDoubles * 8;
//! StateBlock: status i32, fault text length u32, robot time f64, the server's step time f64,
//! left and right ArmState (2 x 30 f64), testbed pose estimate (7 f64), then the fault text.
inline constexpr std::size_t kStateFixedSize = 4 + 4 + 8 + 8 + 2 * kArmDoubles * 8 + 7 * 8;
//! HelloInfo: period f64, the server's hold timeout f64, lockstep u8, 7 pad bytes.
inline constexpr std::size_t kHelloInfoSize = 24;
//! StatusBlock: constraint_1 u8, constraint_2 u8, session active u8, held u8, 4 pad bytes, then
//! the commanded pose of each arm (2 x 7 f64).
inline constexpr std::size_t kStatusSize = 8 + 14 * 8;
//! CaptureInfo: width u32, height u32, fx fy cx cy f64, camera pose in the base frame 7 f64,
//! optical frame u8 (0 = opencv, 1 = opengl), 7 pad bytes.
inline constexpr std::size_t kCaptureInfoSize = 8 + 4 * 8 + 7 * 8 + 8;
//! The largest fault text a StateBlock carries [bytes].
inline constexpr std::size_t kMaxFaultText = 256;
inline constexpr std::size_t kMaxStateSize = kStateFixedSize + kMaxFaultText;

//! Writes the header into out[0, 24).
void pack_header(const Header& header, std::uint8_t* out);
//! Reads a header; false if the buffer is shorter than a header or the magic is wrong. The version
//! is returned as read (the caller compares it).
bool unpack_header(const std::uint8_t* in, std::size_t size, Header& header);

//! A CommandBlock.
struct Commands {
  std::array<Vector7, 2> pose;
  std::array<double, 2> gripper{};
};
void pack_commands(const Commands& commands, std::uint8_t* out);
void unpack_commands(const std::uint8_t* in, Commands& commands);

//! A StateBlock.
struct StateReply {
  Status status = Status::Ok;
  double time = 0.0;
  double server_step_s = 0.0;
  std::array<ArmState, 2> arms;
  Vector7 testbed = Vector7::Zero();
  std::string fault;  //!< at most kMaxFaultText bytes are sent
};
//! Packs into out (capacity kMaxStateSize); returns the size written.
std::size_t pack_state(const StateReply& state, std::uint8_t* out);
//! Unpacks; false if the size does not match the fixed part plus the fault text length, or the
//! status is not a Status.
bool unpack_state(const std::uint8_t* in, std::size_t size, StateReply& state);

//! Copies the sensed state of `robot` (time, both arms, testbed estimate, fault text) into `state`.
void read_robot(const RobotInterface& robot, StateReply& state);

}  // namespace dlomimic::remote
