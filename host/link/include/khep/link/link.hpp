// The link as the rest of khepd sees it: a stream of LinkEvents (session up,
// session down, a message received with its robot time) and a Send() for
// host-to-robot messages. Two implementations exist: SerialLink (a real or
// pseudo-terminal port, binary or stock protocol) and ReplayLink (a .klog,
// in host/log). Both derive every event from the same Records through one
// RecordAssembler (record.hpp), so a replay yields exactly the events the
// live run saw.
#ifndef KHEP_HOST_LINK_LINK_HPP_
#define KHEP_HOST_LINK_LINK_HPP_

#include <cstdint>
#include <optional>
#include <string>
#include <variant>

#include "khep/link/protocol.hpp"

namespace khep::link {

enum class Protocol : uint8_t {
  kAuto = 0,    // binary HELLO first, then the stock B command
  kBinary = 1,  // the khep firmware (common/include/khep/proto.h)
  kStock = 2,   // an unmodified Khepera II: ASCII commands, CR LF replies
};
const char* ProtocolName(Protocol p);
// "auto", "binary" or "stock"; std::nullopt for anything else.
std::optional<Protocol> ParseProtocol(const std::string& s);

// A session began: the handshake succeeded (binary: HELLO with our version
// and schema hash, then INFO; stock: a reply to B).
struct SessionUp {
  Protocol protocol = Protocol::kBinary;
  ::khep_hello hello{};  // binary only
  ::khep_info info{};    // binary only
  std::string version;   // stock: the B reply ("b,5.02,5.01"); binary: ""
  uint32_t gap_ms = 0;   // host time the link was down before this, 0 first
};

// The session ended: port closed or vanished, peer silent, peer reset.
struct SessionDown {
  std::string reason;
};

// A message from the robot. Stock replies arrive already assembled into
// TELEMETRY (from H, with the latest N) and AMBIENT (from O) messages.
struct Received {
  Message message;
  uint32_t robot_t_ms = 0;  // the message's own time, else the last known
  bool stock = false;       // synthesised from stock replies: t_ms is host
                            // time (the stock ROM has no readable clock) and
                            // the firmware pose fields are not valid
};

using LinkEvent = std::variant<SessionUp, SessionDown, Received>;

// One line describing an event, for the live log and tests.
std::string ToString(const LinkEvent& e);

// Round-trip time summary (host clock, microseconds).
struct RttStats {
  uint64_t n = 0;
  uint64_t last_us = 0;
  uint64_t min_us = 0;
  uint64_t max_us = 0;
  uint64_t sum_us = 0;
  void Add(uint64_t us);
  uint64_t mean_us() const { return n ? sum_us / n : 0; }
};

// Link counters since the link was created (they survive reconnects).
struct LinkStats {
  uint64_t rx_bytes = 0;
  uint64_t tx_bytes = 0;
  uint64_t rx_frames = 0;          // valid binary frames, or stock reply lines
  uint64_t rx_accepted_bytes = 0;  // their bytes (a stock line with its CR LF)
  uint64_t tx_frames = 0;          // frames or command lines written
  uint64_t rx_bad_crc = 0;         // parser counters, summed over sessions
  uint64_t rx_bad_len = 0;
  uint64_t rx_unknown_id = 0;
  uint64_t rx_seq_gaps = 0;  // frames lost in transit, by sequence number
  uint64_t rx_skipped = 0;   // bytes discarded while hunting for frames
  uint64_t acks = 0;
  uint64_t nacks = 0;
  uint64_t retries = 0;     // commands sent again after an ACK timeout
  uint64_t cmd_failed = 0;  // commands given up after max retries
  uint64_t pings = 0;
  uint64_t pongs = 0;
  uint64_t stock_stray = 0;        // lines that answered nothing we asked
  uint64_t stock_stray_bytes = 0;  // their bytes (and those of over-long lines)
  uint64_t stock_timeouts = 0;     // stock commands whose reply never came
  uint64_t sessions = 0;           // SessionUp count
  uint64_t disconnects = 0;        // SessionDown count
  uint64_t reopen_attempts = 0;
  uint64_t reopens = 0;        // port reopened after a failure (an unplug, a hangup)
  uint64_t resyncs = 0;        // sessions up again after one ended
  uint64_t silences = 0;       // the robot silent for silence_stop_ms while up
  uint64_t silence_stops = 0;  // stops sent because of such a silence
  uint64_t down_ms_total = 0;  // host time spent without a session
  uint64_t last_gap_ms = 0;
  uint64_t last_reconnect_ms = 0;  // port back -> session up, last time
  RttStats rtt;                    // PING->PONG, command->ACK, stock cmd->reply

  // Errors worth a user's attention: corrupt or lost frames, refusals,
  // failed commands, stray stock lines and missing replies.
  uint64_t errors() const {
    return rx_bad_crc + rx_bad_len + rx_unknown_id + rx_seq_gaps + nacks + cmd_failed +
           stock_timeouts;
  }
  // Bytes received that belong to no accepted frame or reply line: hunted
  // past, in rejected frames, stray or over-long stock lines, whichever
  // protocol read them (auto: both read the same bytes).
  uint64_t garbage_bytes() const {
    return rx_bytes > rx_accepted_bytes ? rx_bytes - rx_accepted_bytes : 0;
  }
  // "rx_frames=... tx_frames=... ...": every counter, key=value.
  std::string ToString() const;
  // What went wrong on the line, for a person: "3 frames failed their CRC
  // (not acted on), 1 silences (wheels stopped); 412 bytes outside accepted
  // frames; 1002 ms without a session", or empty when nothing did (the few
  // bytes of a robot's boot before the first frame are not damage).
  std::string DamageText() const;
};

// What khepd's pipeline talks to. Not thread-safe.
class LinkInterface {
 public:
  virtual ~LinkInterface() = default;

  // Runs the link for at most timeout_ms and returns the next event, or
  // std::nullopt when none arrived in time (a replay returns at once, and
  // returns std::nullopt only at its end).
  virtual std::optional<LinkEvent> Poll(int timeout_ms) = 0;

  // Sends a host-to-robot message. Binary: framed, and ACK-tracked with
  // bounded retries for commands; a newer command of the same id replaces
  // an unacknowledged older one. Stock: translated where the ROM has a
  // command (SET_SPEED and STOP: D, LED: L), otherwise dropped. Replay:
  // counted and dropped. Returns false when the message could not be
  // queued (no session, or no stock equivalent).
  virtual bool Send(const Message& m) = 0;

  // Stops the wheels before exit: STOP(SHUTDOWN) until acknowledged, or
  // D,0,0 until answered, within timeout_ms. True when confirmed. A binary
  // link then asks for the firmware's STATS, so they end up in the log.
  virtual bool StopWheels(int timeout_ms) = 0;

  // True when no more events will come (replay exhausted, or a fatal
  // error such as a protocol mismatch: see error()).
  virtual bool AtEnd() const = 0;
  // Why the link is at its end with an error; empty otherwise.
  virtual const std::string& error() const = 0;

  virtual const LinkStats& stats() const = 0;
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_LINK_HPP_
