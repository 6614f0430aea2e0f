// SerialLink: khepd's end of a serial port (a real RS-232 port, a USB
// adapter, or the pseudo-terminal of khep-sim), speaking the khep binary
// protocol or the stock Khepera II ASCII protocol.
//
// Binary session (common/include/khep/proto.h):
//   handshake  send REQUEST(HELLO); expect HELLO, then INFO. HELLO and
//              REQUEST are frozen, so a firmware of another protocol version
//              still answers, and a mismatch of version or schema hash is a
//              fatal error() that names both sides' versions and hashes.
//   heartbeat  PING whenever nothing was sent for heartbeat_ms of robot
//              time (TELEMETRY t_ms) or of host time, so the firmware's
//              link watchdog (500 ms) stays fed even in fast simulation.
//   commands   every host-to-robot message but PING and REQUEST expects an
//              ACK (or NACK); after ack_timeout_ms it is sent again with a
//              new sequence number, at most max_retries times. A newer
//              command of the same id replaces an unacknowledged one.
//   stream     when the firmware's TELEMETRY period does not fit half the
//              baud rate (or telemetry_period_ms is set), SET_STREAM.
// Stock driver (khepera2-hardware.md section 4): B as the handshake, then
// H, N and O polled round-robin with up to stock_in_flight commands queued
// (the ROM answers in order), D for wheel speeds ahead of the polls, CR LF
// replies parsed line by line; banners, echoes and "Command not found"
// lines are skipped and counted. Robot time is synthesised from host time,
// as the ROM has no clock to read.
// Auto: binary HELLO first (handshake_tries), then B, alternating.
//
// Faults: a read or write error, or a hangup, closes the port; the link
// emits SessionDown, reopens with exponential backoff (reopen_min_ms ..
// reopen_max_ms), logs each distinct open error and the gap, and starts a
// new handshake. A peer silent for silence_ms also ends the session (the
// handshake restarts on the same port). Nothing of the pipeline's state
// lives here, so the daemon keeps its pose, map and task across the gap.
//
// Every byte written or read becomes a Record given to the tap (the log)
// before the event it causes is queued; events come from one
// RecordAssembler, fed the tap's Records (a received frame: the message
// decoded from it, once), which is what makes replay exact.
#ifndef KHEP_HOST_LINK_SERIAL_LINK_HPP_
#define KHEP_HOST_LINK_SERIAL_LINK_HPP_

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "khep/link/link.hpp"
#include "khep/link/record.hpp"
#include "khep/io/serial_port.hpp"

namespace khep::link {

struct SerialLinkOptions {
  std::string port;              // device path, e.g. /dev/ttyUSB0
  int baud = 115200;             // one of io::kSupportedBauds
  Protocol protocol = Protocol::kAuto;
  int handshake_timeout_ms = 300;  // wait per HELLO or B attempt
  int handshake_tries = 2;       // attempts per protocol before auto switches
  int heartbeat_ms = 200;        // PING after this long without sending
  int ack_timeout_ms = 100;      // plus 4 frames' line time (host time);
                                 // robot time adds 2 telemetry periods
  int max_retries = 3;           // resends before a command is given up
  int silence_ms = 1000;         // no valid frame or line: session over
  int reopen_min_ms = 50;        // first reopen delay after a port failure
  int reopen_max_ms = 250;       // backoff cap: a failed open() is cheap
  uint16_t telemetry_period_ms = 0;  // 0: firmware's, if the baud allows
  int stock_in_flight = 2;       // stock commands sent ahead of replies
  int stats_every_ms = 1000;     // host time between kStats records
};

class SerialLink final : public LinkInterface {
 public:
  // tap may be null (nothing logged); it must outlive the link. epoch_us
  // is the io::MonotonicUs() value that is host time 0 in the Records.
  SerialLink(SerialLinkOptions options, RecordTap* tap, uint64_t epoch_us);
  ~SerialLink() override;

  // First open of the port, then the handshake starts on Poll(). Returns
  // kOk or why the port cannot be opened (the daemon's startup error).
  io::IoError Open();

  std::optional<LinkEvent> Poll(int timeout_ms) override;
  bool Send(const Message& m) override;
  bool StopWheels(int timeout_ms) override;
  bool AtEnd() const override { return state_ == State::kFatal; }
  const std::string& error() const override { return error_; }
  const LinkStats& stats() const override;

  bool session_up() const { return state_ == State::kUp; }
  // Protocol of the current (or last) session attempt.
  Protocol protocol() const { return attempt_; }
  // Writes the kShutdown kBegin record: the pipeline has taken its last
  // event (drain the queued ones with Poll(0) first); a replay stops here.
  void MarkShutdown();
  // Writes a kNote record (e.g. the daemon's own remarks) through the tap.
  void Note(const std::string& text);

 private:
  enum class State { kClosed, kHandshake, kUp, kFatal };

  struct Pending {             // a binary command awaiting ACK
    Message message;
    uint8_t id = 0;
    uint8_t seq = 0;
    uint64_t sent_us = 0;
    uint32_t sent_robot_t_ms = 0;
    int tries = 0;
  };
  struct InFlight {            // a stock command awaiting its reply
    char letter = 0;           // expected reply letter (lower case)
    uint64_t sent_us = 0;
    bool stop = false;         // D,0,0
  };

  uint64_t Now() const;        // host time since epoch, microseconds
  void Stamp(Record* r);       // host and robot time, then the tap
  void Emit(Record r);         // tap, then assemble into an event
  // A received frame's record, tapped; its event from m, decoded once.
  void EmitReceived(Record r, const Message& m);
  void Fatal(const std::string& why);
  void PortFailed(const io::IoError& e);
  void TryReopen(uint64_t now);
  void StartHandshake(uint64_t now);
  void SendHandshake(uint64_t now);
  void EndSession(const std::string& reason, uint64_t now);
  void BeginSession(uint64_t now);
  void ReadAvailable(uint64_t now);
  void Tick(uint64_t now);
  bool Transmit(RecordKind kind, const uint8_t* data, size_t len);

  // binary
  void OnFrame(const ::khep_frame& f, uint64_t now);
  bool SendFrame(const Message& m, uint64_t now);
  void SendCommand(const Message& m, uint64_t now);
  void BinaryTick(uint64_t now);
  void AccumulateParser();

  // stock
  void OnLine(const std::string& line, uint64_t now);
  void StockTick(uint64_t now);
  bool SendLine(const std::string& line, char reply, uint64_t now,
                bool stop = false);
  uint64_t StockReplyTimeoutUs() const;

  SerialLinkOptions opt_;
  RecordTap* tap_;
  uint64_t epoch_us_;
  io::SerialPort port_;
  RecordAssembler assembler_;
  std::deque<LinkEvent> events_;
  mutable LinkStats stats_;
  std::string error_;

  State state_ = State::kClosed;
  Protocol attempt_ = Protocol::kBinary;
  int tries_ = 0;
  uint64_t last_try_us_ = 0;
  uint64_t last_rx_us_ = 0;       // last valid frame or reply line
  uint64_t last_tx_us_ = 0;
  uint64_t last_stats_us_ = 0;
  uint64_t down_since_us_ = 0;    // 0: not down (or never up)
  bool ever_up_ = false;
  uint64_t reopen_at_us_ = 0;
  int backoff_ms_ = 0;
  uint64_t reopened_us_ = 0;
  std::string last_open_error_;

  // binary session
  FrameDecoder decoder_;
  LinkStats parser_base_;         // parser counters of earlier sessions
  uint8_t tx_seq_ = 0;
  ::khep_hello hello_{};
  ::khep_info info_{};
  bool have_hello_ = false;
  bool have_robot_t_ = false;
  uint32_t robot_t_ms_ = 0;
  uint32_t robot_t_at_tx_ms_ = 0;
  std::vector<Pending> pending_;
  uint32_t ping_token_ = 0;
  std::deque<std::pair<uint32_t, uint64_t>> pings_;  // token, sent_us
  bool stop_confirmed_ = false;
  bool got_fw_stats_ = false;

  // stock driver
  std::string line_;
  std::deque<InFlight> in_flight_;
  int poll_index_ = 0;
  std::optional<std::pair<int, int>> drive_;  // D to send next
  std::deque<std::pair<int, int>> leds_;      // L to send
  int consecutive_timeouts_ = 0;
  std::string stock_version_;                 // the B reply
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_SERIAL_LINK_HPP_
