// SerialLink: khepd's end of a serial port (a real RS-232 port, a USB
// adapter, or the pseudo-terminal of khep-sim). It supervises the port and
// runs the session of one protocol over it: BinarySession (the khep
// firmware, binary_session.hpp) or StockDriver (the stock Khepera II ROM,
// stock_driver.hpp), both behind session.hpp's Session.
//
// Handshake: a session attempt sends its protocol's greeting every
// handshake_timeout_ms. Auto: binary HELLO first (handshake_tries), then B,
// alternating; a binary frame during a stock attempt wins.
//
// Faults: a read or write error, or a hangup, closes the port; the link
// emits SessionDown, reopens with exponential backoff (reopen_min_ms ..
// reopen_max_ms), logs each distinct open error and the gap, and starts a
// new handshake. A peer silent for silence_stop_ms while the session is up
// gets the protocol's stop (HoldMessage: the robot may still hear us, and
// our heartbeats would keep its own watchdog fed), once per silence; one
// silent for silence_ms (or one that stops answering) ends the session (the
// handshake restarts on the same port). Nothing of the pipeline's state
// lives here, so the daemon keeps its pose, map and task across the gap.
//
// Whatever arrives, memory and the log stay bounded: a poll reads at most
// kReadBudgetBytes before it runs the timers again, bytes that make no
// frame or reply line are counted (LinkStats::garbage_bytes) and never
// kept, and the log receives only accepted frames and lines, the events,
// and one kStats record per stats_every_ms.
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

#include "khep/io/serial_port.hpp"
#include "khep/link/binary_session.hpp"
#include "khep/link/link.hpp"
#include "khep/link/record.hpp"
#include "khep/link/session.hpp"
#include "khep/link/stock_driver.hpp"

namespace khep::link {

class SerialLink final : public LinkInterface, private SessionHost {
 public:
  // Bytes one poll step reads from the port before the timers run again.
  static constexpr size_t kReadBudgetBytes = 16384;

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
  bool AtEnd() const override { return state_ == Phase::kFatal; }
  const std::string& error() const override { return error_; }
  const LinkStats& stats() const override;

  bool session_up() const { return state_ == Phase::kUp; }
  // Protocol of the current (or last) session attempt.
  Protocol protocol() const { return active_->protocol(); }
  // Writes the kShutdown kBegin record: the pipeline has taken its last
  // event (drain the queued ones with Poll(0) first); a replay stops here.
  void MarkShutdown();
  // Writes a kNote record (e.g. the daemon's own remarks) through the tap.
  void Note(const std::string& text) override;

  // Wall-clock figures for khepd's latency measure (host time since epoch,
  // microseconds), never an input of a decision. last_read_us(): when the
  // read() returned that brought the last byte of the event Poll() returned
  // last. command_writes() counts the messages of Send() written, and
  // last_command_write_us() is when the last one's write() returned; a stock
  // command waiting for a free reply slot is counted when it goes out.
  uint64_t last_read_us() const { return polled_read_us_; }
  uint64_t command_writes() const { return command_writes_; }
  uint64_t last_command_write_us() const { return last_command_write_us_; }

 private:
  // SessionHost
  uint64_t Now() const override;  // host time since epoch, microseconds
  Phase phase() const override { return state_; }
  bool port_open() const override { return port_.is_open(); }
  const RobotClock& robot_clock() const override { return clock_; }
  void SetRobotTime(uint32_t t_ms) override;
  uint64_t last_tx_us() const override { return last_tx_us_; }
  LinkStats& counters() override { return stats_; }
  bool Transmit(RecordKind kind, const uint8_t* data, size_t len, size_t logged_len) override;
  void Emit(Record r) override;  // tap, then assemble into an event
  void EmitReceived(Record r, const Message& m) override;
  void Heard(uint64_t now) override {
    last_rx_us_ = now;
    held_ = false;
  }
  void HandshakeDone(uint64_t now) override;
  void Claim(Session* s) override;
  void PeerReset(Session* s, const std::string& reason, uint64_t now) override;
  void StopConfirmed() override { stop_confirmed_ = true; }
  void Fatal(const std::string& why) override;

  Session* FirstSession();  // the protocol a handshake starts with
  void Stamp(Record* r);    // host and robot time, then the tap
  void PortFailed(const io::IoError& e);
  void TryReopen(uint64_t now);
  void StartHandshake(uint64_t now);
  void SendHandshake(uint64_t now);
  void EndSession(const std::string& reason, uint64_t now);
  void ReadAvailable(uint64_t now);
  void Tick(uint64_t now);

  SerialLinkOptions opt_;
  RecordTap* tap_;
  uint64_t epoch_us_;
  io::SerialPort port_;
  RecordAssembler assembler_;
  struct QueuedEvent {
    LinkEvent event;
    uint64_t read_us;  // read_us_ when it was assembled
  };
  std::deque<QueuedEvent> events_;
  mutable LinkStats stats_;
  std::string error_;

  // The protocols, in the order they read a handshake's bytes: a binary
  // frame wins over the stock attempt of the auto mode.
  BinarySession binary_;
  StockDriver stock_;
  Session* active_;  // the session (attempt) on the port

  Phase state_ = Phase::kClosed;
  RobotClock clock_;
  int tries_ = 0;
  uint64_t last_try_us_ = 0;
  uint64_t last_rx_us_ = 0;  // last valid frame or reply line
  bool held_ = false;        // the wheels were stopped for this silence
  bool stopping_ = false;    // StopWheels runs: a silence hold would stop them twice
  uint64_t last_tx_us_ = 0;
  uint64_t last_stats_us_ = 0;
  uint64_t down_since_us_ = 0;  // 0: not down (or never up)
  bool ever_up_ = false;
  uint64_t reopen_at_us_ = 0;
  int backoff_ms_ = 0;
  uint64_t reopened_us_ = 0;
  std::string last_open_error_;
  bool stop_confirmed_ = false;
  uint64_t read_us_ = 0;         // the last read() that returned bytes
  uint64_t polled_read_us_ = 0;  // read_us of the event Poll() returned last
  bool command_due_ = false;     // Send() accepted a message not yet written
  uint64_t command_writes_ = 0;
  uint64_t last_command_write_us_ = 0;
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_SERIAL_LINK_HPP_
