#pragma once
// A robot in another process: dlomimic::RobotInterface over the robot wire protocol
// (remote/protocol.hpp, docs/robots.md) on a ZeroMQ DEALER socket. One step() is one request and
// one reply: the commands of both arms go out with the cycle counter, the next state of both arms
// and the robot time come back. Everything runs in C++ (the Python binding releases the GIL), so a
// 1 kHz loop on a RemoteRobot never takes the GIL.
//
// Faults end the session for good, within timeout_s of the request:
//   - no reply within timeout_s (the server is gone, stopped or overloaded);
//   - a reply that is not the answer to this cycle: another session id (a restarted server), another
//     cycle (a late reply, an old or reordered one), another type, a malformed size;
//   - an ERROR reply (the server refused: its watchdog held the arms, an unknown session).
// step() then sends a HOLD without waiting (the server holds both arms at their measured poses if it
// is still there; its own watchdog does it otherwise) and throws RobotError naming the fault; every
// later step() throws again, so a late reply is never applied to any later cycle. command_pose and
// command_gripper keep working on the client side (run_plan's hold commands land there), hold()
// tells the server.
//
// Per cycle: no allocation on the client side beyond libzmq's own message buffers; the fault text is
// built only when the session ends.
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dlomimic/remote/protocol.hpp"
#include "dlomimic/robot/robot_interface.hpp"

namespace dlomimic::remote {

//! One traced cycle (RemoteRobot's trace, for the benchmark), steady-clock seconds.
struct CycleTrace {
  double call = 0.0;         //!< step() entered
  double sent = 0.0;         //!< the request was handed to ZeroMQ
  double received = 0.0;     //!< the reply was read
  double server_step = 0.0;  //!< the server's own step time, from the reply [s]
};

class RemoteRobot : public RobotInterface {
 public:
  //! Connects to `address` (a ZeroMQ endpoint, "tcp://127.0.0.1:5555") and opens a session (HELLO),
  //! waiting up to connect_timeout_s for the server. timeout_s bounds every later reply. Throws
  //! ParameterError for bad values, RobotError when no server answers or it speaks another version.
  RemoteRobot(const std::string& address, double timeout_s, double connect_timeout_s, std::size_t trace_cycles);
  ~RemoteRobot() override;
  RemoteRobot(const RemoteRobot&) = delete;
  RemoteRobot& operator=(const RemoteRobot&) = delete;

  double time() const override { return reply_.time; }
  double period() const override { return period_; }
  const ArmState& state(Arm arm) const override { return reply_.arms[static_cast<std::size_t>(arm)]; }
  Vector7 testbed_pose_estimate() const override { return reply_.testbed; }
  //! Stored for the next step(); a non-finite pose or a quaternion off unit length by more than
  //! 1e-3 is rejected (InvalidInput, the previous command kept), like the simulated robot.
  Status command_pose(Arm arm, const Eigen::Ref<const Vector7>& pose) override;
  //! Stored for the next step(); a non-finite or negative force is rejected (InvalidInput).
  Status command_gripper(Arm arm, double force) override;
  //! One request/reply. Returns the server robot's status (Ok, SafetyStop, PhysicsError; fault()
  //! says why); throws RobotError on a fault of the connection (see above).
  Status step() override;
  const std::string& fault() const override { return reply_.fault; }

  //! The judge, asked of the server (the simulator's constraint_status). Throws RobotError on a
  //! timeout or a refusal.
  std::pair<bool, bool> constraint_status();
  //! Tells the server to hold both arms at their measured poses and ends the session. Waits up to
  //! timeout_s for the acknowledgement unless the session already ended on a silent server; returns
  //! whether the server acknowledged. Never throws.
  bool hold();

  std::uint64_t session() const { return session_; }
  std::uint64_t cycle() const { return cycle_; }  //!< cycles completed in this session
  bool ended() const { return ended_; }
  const std::string& end_reason() const { return end_reason_; }
  double timeout() const { return timeout_s_; }
  double server_hold_timeout() const { return server_hold_timeout_; }  //!< [s]
  bool lockstep() const { return lockstep_; }  //!< the server's robot waits for every step (a simulator)
  const Commands& commands() const { return commands_; }
  //! Steady-clock time at which the session ended [s] (NaN while it runs).
  double ended_at() const { return ended_at_; }
  const std::vector<CycleTrace>& trace() const { return trace_; }
  std::size_t traced() const { return traced_; }
  const std::string& address() const { return address_; }

 private:
  struct Socket;
  [[noreturn]] void fail(std::string reason, bool server_silent);
  // Sends the request in out_[0, size) and waits for a reply until `deadline`; false on a timeout.
  bool exchange(std::size_t size, std::chrono::steady_clock::time_point deadline, std::size_t& received);
  // Waits until `deadline` for a reply of `type`, dropping any other; false on a timeout.
  bool await_reply(MessageType type, std::chrono::steady_clock::time_point deadline, std::size_t& received);
  void send_hold_nowait();

  std::string address_;
  double timeout_s_;
  std::unique_ptr<Socket> socket_;
  std::uint64_t session_ = 0;
  std::uint64_t cycle_ = 0;
  double period_ = 0.0;
  double server_hold_timeout_ = 0.0;
  bool lockstep_ = false;
  bool ended_ = false;
  bool server_silent_ = false;
  double ended_at_;
  std::string end_reason_;
  Commands commands_;
  StateReply reply_;
  StateReply incoming_;
  std::vector<std::uint8_t> out_;
  std::vector<std::uint8_t> in_;
  std::vector<CycleTrace> trace_;
  std::size_t traced_ = 0;
};

}  // namespace dlomimic::remote
