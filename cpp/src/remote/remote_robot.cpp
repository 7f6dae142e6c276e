#include "dlomimic/remote/remote_robot.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <zmq.hpp>

#include "dlomimic/error.hpp"
#include "validate.hpp"

namespace dlomimic::remote {

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t) { return std::chrono::duration<double>(t.time_since_epoch()).count(); }

Clock::time_point after(double s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

const char* type_name(MessageType type) {
  switch (type) {
    case MessageType::Hello: return "HELLO";
    case MessageType::Step: return "STEP";
    case MessageType::Capture: return "CAPTURE";
    case MessageType::Status: return "STATUS";
    case MessageType::Hold: return "HOLD";
    case MessageType::Camera: return "CAMERA";
    case MessageType::Error: return "ERROR";
  }
  return "unknown";
}

// The largest reply the robot socket reads: a StateBlock after a HELLO, or an error's text.
constexpr std::size_t kInCapacity = kHeaderSize + kHelloInfoSize + kMaxStateSize + 1024;

}  // namespace

struct RemoteRobot::Socket {
  zmq::context_t context{1};
  zmq::socket_t socket{context, zmq::socket_type::dealer};
};

RemoteRobot::RemoteRobot(const std::string& address, double timeout_s, double connect_timeout_s,
                         std::size_t trace_cycles)
    : address_(address), timeout_s_(timeout_s), ended_at_(std::numeric_limits<double>::quiet_NaN()),
      out_(kHeaderSize + kCommandSize + 64), in_(kInCapacity), trace_(trace_cycles) {
  require::positive("RemoteRobot: timeout_s", timeout_s, " s");
  require::positive("RemoteRobot: connect_timeout_s", connect_timeout_s, " s");
  if (!(timeout_s <= 3600.0 && connect_timeout_s <= 3600.0)) {
    throw ParameterError("RemoteRobot: timeout_s and connect_timeout_s must be at most 3600 s");
  }
  reply_.fault.reserve(kMaxFaultText);
  incoming_.fault.reserve(kMaxFaultText);
  socket_ = std::make_unique<Socket>();
  try {
    socket_->socket.set(zmq::sockopt::linger, 0);
    socket_->socket.connect(address);
  } catch (const zmq::error_t& e) {
    throw ParameterError("RemoteRobot: cannot connect to '" + address + "': " + e.what());
  }
  Header hello{kVersion, MessageType::Hello, 0, 0};
  pack_header(hello, out_.data());
  std::size_t n = 0;
  if (!exchange(kHeaderSize, after(connect_timeout_s), n)) {
    char text[160];
    std::snprintf(text, sizeof text, "no robot server answered at %s within %.1f s", address.c_str(),
                  connect_timeout_s);
    throw RobotError(std::string("RemoteRobot: ") + text);
  }
  Header h;
  if (!unpack_header(in_.data(), n, h)) throw RobotError("RemoteRobot: the server at " + address + " does not speak the dlomimic robot protocol");
  if (h.version != kVersion) {
    throw RobotError("RemoteRobot: the server at " + address + " speaks protocol version " +
                     std::to_string(h.version) + ", this client version " + std::to_string(kVersion));
  }
  if (h.type == MessageType::Error || h.type != MessageType::Hello || h.session == 0 ||
      n < kHeaderSize + kHelloInfoSize || !unpack_state(in_.data() + kHeaderSize + kHelloInfoSize,
                                                         n - kHeaderSize - kHelloInfoSize, reply_)) {
    std::string why = h.type == MessageType::Error && n >= kHeaderSize + 8
                          ? std::string(reinterpret_cast<const char*>(in_.data() + kHeaderSize + 8), n - kHeaderSize - 8)
                          : std::string("a malformed ") + type_name(h.type) + " reply to HELLO";
    throw RobotError("RemoteRobot: the server at " + address + " refused the session: " + why);
  }
  session_ = h.session;
  const std::uint8_t* p = in_.data() + kHeaderSize;
  std::memcpy(&period_, p, 8);
  std::memcpy(&server_hold_timeout_, p + 8, 8);
  lockstep_ = p[16] != 0;
  if (!(std::isfinite(period_) && period_ > 0.0)) {
    throw RobotError("RemoteRobot: the server at " + address + " sent a period of " + std::to_string(period_) + " s");
  }
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm);
    commands_.pose[a] = reply_.arms[a].pose;  // holding where the arm is
    commands_.gripper[a] = reply_.arms[a].gripper_command;
  }
}

RemoteRobot::~RemoteRobot() {
  if (!ended_) send_hold_nowait();
}

Status RemoteRobot::command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) {
  if (!pose.allFinite() || std::abs(pose.tail<4>().norm() - 1.0) > 1e-3) return Status::InvalidInput;
  commands_.pose[static_cast<std::size_t>(arm)] = pose;
  return Status::Ok;
}

Status RemoteRobot::command_gripper(Arm arm, double force) {
  if (!std::isfinite(force) || force < 0.0) return Status::InvalidInput;
  commands_.gripper[static_cast<std::size_t>(arm)] = force;
  return Status::Ok;
}

bool RemoteRobot::exchange(std::size_t size, Clock::time_point deadline, std::size_t& received) {
  zmq::socket_t& s = socket_->socket;
  // A full queue (no peer for a long time) counts as a silent server.
  if (!s.send(zmq::buffer(out_.data(), size), zmq::send_flags::dontwait)) return false;
  if (!trace_.empty() && traced_ < trace_.size()) trace_[traced_].sent = seconds(Clock::now());
  zmq::pollitem_t item{static_cast<void*>(s), 0, ZMQ_POLLIN, 0};
  while (true) {
    const auto left = deadline - Clock::now();
    if (left <= Clock::duration::zero()) return false;
    // zmq_poll counts milliseconds: round up, the deadline is checked again after it.
    const auto ms = std::chrono::ceil<std::chrono::milliseconds>(left);
    if (zmq::poll(&item, 1, ms) > 0) break;
  }
  const auto r = s.recv(zmq::mutable_buffer(in_.data(), in_.size()), zmq::recv_flags::dontwait);
  if (!r) return false;
  received = r->truncated() ? in_.size() + 1 : r->size;  // too large: malformed
  return true;
}

Status RemoteRobot::step() {
  if (ended_) throw RobotError("RemoteRobot: the session has ended (" + end_reason_ + ")");
  const auto call = Clock::now();
  const bool tracing = traced_ < trace_.size();
  if (tracing) trace_[traced_].call = seconds(call);
  const std::uint64_t cycle = cycle_ + 1;
  pack_header(Header{kVersion, MessageType::Step, session_, cycle}, out_.data());
  pack_commands(commands_, out_.data() + kHeaderSize);
  std::size_t n = 0;
  const auto deadline = call + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s_));
  if (!exchange(kHeaderSize + kCommandSize, deadline, n)) {
    char text[200];
    std::snprintf(text, sizeof text, "no reply to cycle %llu within %.0f ms (the server is gone, stopped or overloaded)",
                  static_cast<unsigned long long>(cycle), 1e3 * timeout_s_);
    fail(text, true);
  }
  Header h;
  if (n > in_.size() || !unpack_header(in_.data(), n, h) || h.version != kVersion) {
    fail("a reply to cycle " + std::to_string(cycle) + " that is not the dlomimic robot protocol version " +
             std::to_string(kVersion), false);
  }
  if (h.type == MessageType::Error) {
    std::string text = n >= kHeaderSize + 8
                           ? std::string(reinterpret_cast<const char*>(in_.data() + kHeaderSize + 8), n - kHeaderSize - 8)
                           : std::string("(no text)");
    fail("the server refused cycle " + std::to_string(cycle) + ": " + text, false);
  }
  if (h.session != session_) {
    fail("a reply from another session (" + std::to_string(h.session) + ", this is " + std::to_string(session_) +
             "): the server was restarted; refused", false);
  }
  if (h.type != MessageType::Step || h.cycle != cycle) {
    fail(std::string("a ") + type_name(h.type) + " reply for cycle " + std::to_string(h.cycle) +
             " to the STEP of cycle " + std::to_string(cycle) + " (late, old or out of order); refused", false);
  }
  if (!unpack_state(in_.data() + kHeaderSize, n - kHeaderSize, incoming_)) {
    fail("a malformed state in the reply to cycle " + std::to_string(cycle), false);
  }
  std::swap(reply_, incoming_);  // the strings keep their reserved capacity: no allocation
  cycle_ = cycle;
  if (tracing) {
    trace_[traced_].received = seconds(Clock::now());
    trace_[traced_].server_step = reply_.server_step_s;
    ++traced_;
  }
  return reply_.status;
}

void RemoteRobot::fail(std::string reason, bool server_silent) {
  ended_ = true;
  server_silent_ = server_silent;
  ended_at_ = seconds(Clock::now());
  end_reason_ = std::move(reason);
  send_hold_nowait();
  throw RobotError("RemoteRobot (" + address_ + "): " + end_reason_);
}

void RemoteRobot::send_hold_nowait() {
  try {
    pack_header(Header{kVersion, MessageType::Hold, session_, cycle_}, out_.data());
    (void)socket_->socket.send(zmq::buffer(out_.data(), kHeaderSize), zmq::send_flags::dontwait);
  } catch (const zmq::error_t&) {
    // Best effort: the server's watchdog holds the arms if this never arrives.
  }
}

bool RemoteRobot::await_reply(MessageType type, Clock::time_point deadline, std::size_t& received) {
  // Replies to earlier requests (a late STEP after a fault) may come first: only `type` counts.
  zmq::socket_t& s = socket_->socket;
  zmq::pollitem_t item{static_cast<void*>(s), 0, ZMQ_POLLIN, 0};
  while (true) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0 || zmq::poll(&item, 1, left) <= 0) return false;
    const auto r = s.recv(zmq::mutable_buffer(in_.data(), in_.size()), zmq::recv_flags::dontwait);
    if (!r) continue;
    Header h;
    received = r->truncated() ? in_.size() + 1 : r->size;
    if (received <= in_.size() && unpack_header(in_.data(), received, h) && h.type == type) return true;
  }
}

bool RemoteRobot::hold() {
  const bool silent = ended_ && server_silent_;
  if (!ended_) {
    ended_ = true;
    ended_at_ = seconds(Clock::now());
    end_reason_ = "held by the client";
  }
  if (silent) {
    send_hold_nowait();  // read if the server wakes up; its watchdog holds the arms otherwise
    return false;
  }
  try {
    pack_header(Header{kVersion, MessageType::Hold, session_, cycle_}, out_.data());
    if (!socket_->socket.send(zmq::buffer(out_.data(), kHeaderSize), zmq::send_flags::dontwait)) return false;
    std::size_t n = 0;
    Header h;
    return await_reply(MessageType::Hold, after(timeout_s_), n) && unpack_header(in_.data(), n, h) &&
           h.session == session_;
  } catch (const zmq::error_t&) {
    return false;
  }
}

std::pair<bool, bool> RemoteRobot::constraint_status() {
  if (ended_ && server_silent_) {
    throw RobotError("RemoteRobot (" + address_ + "): constraint_status: the server stopped answering (" +
                     end_reason_ + ")");
  }
  pack_header(Header{kVersion, MessageType::Status, session_, cycle_}, out_.data());
  std::size_t n = 0;
  if (!socket_->socket.send(zmq::buffer(out_.data(), kHeaderSize), zmq::send_flags::dontwait) ||
      !await_reply(MessageType::Status, after(timeout_s_), n)) {
    throw RobotError("RemoteRobot (" + address_ + "): no reply to constraint_status within " +
                     std::to_string(static_cast<int>(1e3 * timeout_s_)) + " ms");
  }
  if (n != kHeaderSize + kStatusSize) {
    throw RobotError("RemoteRobot (" + address_ + "): a malformed reply to constraint_status");
  }
  return {in_[kHeaderSize] != 0, in_[kHeaderSize + 1] != 0};
}

}  // namespace dlomimic::remote
