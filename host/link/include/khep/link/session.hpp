// The seam between SerialLink (the port supervisor) and the protocol it
// speaks over the port. SerialLink owns the port, the log tap, the events,
// the counters and the robot clock, and runs the handshake attempts; a
// Session is one protocol: how it says hello, how it reads bytes, what it
// sends on its own (heartbeats, polls, retries) and how it turns a Message
// into something the robot understands. Two exist: BinarySession (the khep
// firmware) and StockDriver (the Khepera II ROM).
#ifndef KHEP_HOST_LINK_SESSION_HPP_
#define KHEP_HOST_LINK_SESSION_HPP_

#include <cstddef>
#include <cstdint>
#include <string>

#include "khep/link/link.hpp"
#include "khep/link/record.hpp"

namespace khep::link {

struct SerialLinkOptions {
  std::string port;   // device path, e.g. /dev/ttyUSB0
  int baud = 115200;  // one of io::kSupportedBauds
  Protocol protocol = Protocol::kAuto;
  int handshake_timeout_ms = 300;  // wait per HELLO or B attempt
  int handshake_tries = 2;         // attempts per protocol before auto switches
  int heartbeat_ms = 200;          // PING after this long without sending
  int ack_timeout_ms = 100;        // plus 4 frames' line time (host time);
                                   // robot time adds 2 telemetry periods
  int max_retries = 3;             // resends before a command is given up
  int silence_stop_ms = 200;       // no valid frame or line: stop the wheels
  int silence_ms = 1000;           // no valid frame or line: session over
  // The peer waits for our answer before it goes on (khep-sim --fast with
  // khepd's lockstep wait): its time stands still while we compute, so the
  // silence clocks run from our last write too, not only from its last
  // frame (else one update longer than silence_stop_ms, a sanitizer build
  // or a busy core, reads as a silent robot and stops it).
  bool peer_waits_for_us = false;
  int reopen_min_ms = 50;            // first reopen delay after a port failure
  int reopen_max_ms = 250;           // backoff cap: a failed open() is cheap
  uint16_t telemetry_period_ms = 0;  // 0: firmware's, if the baud allows
  int stock_in_flight = 2;           // stock commands sent ahead of replies
  int stats_every_ms = 1000;         // host time between kStats records
};

// The robot's clock as the link last saw it: TELEMETRY t_ms (binary) or
// synthesised host time (stock).
struct RobotClock {
  bool known = false;     // t_ms is valid
  uint32_t t_ms = 0;      // latest robot time
  uint32_t at_tx_ms = 0;  // t_ms when the link last wrote to the port
};

class Session;

// What a Session may use of its supervisor. Times are host microseconds
// since the link's epoch.
class SessionHost {
 public:
  enum class Phase { kClosed, kHandshake, kUp, kFatal };

  virtual ~SessionHost() = default;
  virtual uint64_t Now() const = 0;
  virtual Phase phase() const = 0;
  virtual bool port_open() const = 0;
  virtual const RobotClock& robot_clock() const = 0;
  virtual void SetRobotTime(uint32_t t_ms) = 0;
  // Host time of the last write to the port.
  virtual uint64_t last_tx_us() const = 0;
  // Counters the session keeps (acks, retries, stock timeouts, ...).
  virtual LinkStats& counters() = 0;

  // Logs the first logged_len bytes of data as a record of kind, then
  // writes all len bytes to the port. False when the port is closed or the
  // write failed (the port is then closed and the session ended).
  virtual bool Transmit(RecordKind kind, const uint8_t* data, size_t len, size_t logged_len) = 0;
  // Stamps r with the host and robot time and gives it to the tap; its
  // event, if any, is queued (Emit) or built from m, the message the
  // session decoded from r's frame (EmitReceived).
  virtual void Emit(Record r) = 0;
  virtual void EmitReceived(Record r, const Message& m) = 0;
  virtual void Note(const std::string& text) = 0;

  // The peer answered: resets the silence timer.
  virtual void Heard(uint64_t now) = 0;
  // The handshake succeeded: the session is up (SessionUp is logged).
  virtual void HandshakeDone(uint64_t now) = 0;
  // During a handshake, this session's peer answered: speak its protocol.
  virtual void Claim(Session* s) = 0;
  // s's peer reset: the session ends with reason, and a handshake in s's
  // protocol waits for the peer's own greeting on the same port.
  virtual void PeerReset(Session* s, const std::string& reason, uint64_t now) = 0;
  // The wheels' stop was confirmed (STOP acknowledged, D,0,0 answered).
  virtual void StopConfirmed() = 0;
  // An unrecoverable error (protocol mismatch): the link ends.
  virtual void Fatal(const std::string& why) = 0;
};

// One protocol over the supervisor's port. Not thread-safe; called only by
// the supervisor, from Poll(), Send() and StopWheels().
class Session {
 public:
  virtual ~Session() = default;
  virtual Protocol protocol() const = 0;

  // A new handshake starts on the port: forget what the last one left.
  virtual void Reset() = 0;
  // The auto mode switched to this protocol during a handshake.
  virtual void Selected() {}
  // Handshake attempt number attempt (1 for the first on this protocol).
  virtual void SendHandshake(int attempt, uint64_t now) = 0;
  // Fills what this protocol contributes to the SessionUp record.
  virtual void DescribeSession(SessionUp* up) const = 0;
  // The session is up and its SessionUp logged.
  virtual void OnSessionUp(uint64_t now) = 0;
  // The session ended: drop what waits for an answer.
  virtual void OnSessionDown() = 0;

  // True when this protocol reads the port during a handshake of another
  // (a binary peer may answer the stock attempt of the auto mode).
  virtual bool ListensDuringOtherHandshake() const { return false; }
  // Bytes read from the port.
  virtual void OnBytes(const uint8_t* data, size_t len, uint64_t now) = 0;
  // Timers: retries, heartbeats, polls, reply timeouts (handshake and up).
  virtual void Tick(uint64_t now) = 0;
  // The peer stopped answering although the port is fine.
  virtual bool Unresponsive() const { return false; }

  // Sends m while the session is up (LinkInterface::Send's contract).
  virtual bool Send(const Message& m, uint64_t now) = 0;
  // The message that stops the wheels in this protocol, at shutdown.
  virtual Message StopMessage() const = 0;
  // The one that stops them while the session goes on (the robot fell
  // silent): the same unless the protocol tells the two apart.
  virtual Message HoldMessage() const { return StopMessage(); }
  // A stop was sent but is neither confirmed nor still awaited.
  virtual bool StopLost() const { return false; }
  // Asks the peer for a last report before the link closes; false when
  // this protocol has none. FinalReportIn() tells when it arrived.
  virtual bool RequestFinalReport(uint64_t now) {
    (void)now;
    return false;
  }
  virtual bool FinalReportIn() const { return true; }

  // Adds this protocol's counters (the frame parser's) to s.
  virtual void ReportCounters(LinkStats* s) const { (void)s; }
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_SESSION_HPP_
