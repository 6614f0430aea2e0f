// Records: the unit of the .klog and of replay. Every byte the link sends
// or receives, and every session event, becomes one Record at the moment it
// happens; a RecordTap (the log writer) stores it. RecordAssembler turns
// Records into LinkEvents, and SerialLink produces its events by running its
// own Records through it, so replaying a log gives the same events by
// construction (DESIGN.md 3: record and replay through one pipeline).
#ifndef KHEP_HOST_LINK_RECORD_HPP_
#define KHEP_HOST_LINK_RECORD_HPP_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/link/link.hpp"

namespace khep::link {

// Stored as one byte in the .klog: never renumber.
enum class RecordKind : uint8_t {
  kRxFrame = 1,  // a valid binary frame from the robot (whole frame bytes)
  kTxFrame = 2,  // a binary frame we wrote
  kRxLine = 3,   // a stock reply line, without its CR LF
  kTxLine = 4,   // a stock command line we wrote, without its terminator
  kEvent = 5,    // data[0] is an EventType, the rest its payload
};

// Stored as data[0] of a kEvent record: never renumber.
enum class EventType : uint8_t {
  kSessionUp = 1,    // protocol, HELLO, INFO, gap, stock version
  kSessionDown = 2,  // reason text
  kConfig = 3,       // the effective khepd configuration, YAML text
  kStats = 4,        // LinkStats::ToString()
  kNote = 5,         // free text (port errors, reconnect attempts)
  kShutdown = 6,     // one byte, a ShutdownPhase
  // 7 is taken: operator input written by khepd's run loop
  // (log/input_record.hpp). A new link event type starts at 8.
};
// The event type the link never writes, reserved for operator input records.
inline constexpr uint8_t kOperatorInputEventType = 7;

// Payload of a kShutdown record.
enum class ShutdownPhase : uint8_t {
  kBegin = 0,        // the pipeline took its last event: a replay ends here
  kConfirmed = 1,    // the wheels' stop was acknowledged
  kUnconfirmed = 2,  // it was not (no session, or no answer)
};

struct Record {
  RecordKind kind = RecordKind::kEvent;
  uint64_t host_us = 0;       // host monotonic time since the log started
  bool has_robot_t = false;   // robot_t_ms is the time of this record
  uint32_t robot_t_ms = 0;    // firmware time (stock: synthesised host time)
  std::vector<uint8_t> data;  // frame bytes, line bytes or event payload
};

// Receives every Record in order. The log writer implements it.
class RecordTap {
 public:
  virtual ~RecordTap() = default;
  virtual void OnRecord(const Record& r) = 0;
};

// Event payload builders and readers (kEvent records).
Record MakeSessionUpRecord(const SessionUp& up);
Record MakeSessionDownRecord(const std::string& reason);
Record MakeTextEvent(EventType type, const std::string& text);
Record MakeShutdownRecord(ShutdownPhase phase);
// The phase of a kShutdown record.
std::optional<ShutdownPhase> ShutdownPhaseOf(const Record& r);
std::optional<EventType> EventTypeOf(const Record& r);
// The text of a kConfig, kStats, kNote or kSessionDown record.
std::string EventText(const Record& r);

// The firmware time a message carries, if it carries one (TELEMETRY,
// AMBIENT, PONG, FAULT, STATS).
std::optional<uint32_t> MessageTime(const Message& m);

// A kRxFrame or kTxFrame record of a frame's wire bytes (common/'s
// khep_frame_wire: the bytes as they arrived, CRC included).
Record MakeFrameRecord(RecordKind kind, const ::khep_frame& f);
// The frame a kRxFrame or kTxFrame record holds; std::nullopt for other
// kinds and for bytes that are not one whole frame (khep_frame_from_wire).
std::optional<::khep_frame> FrameOf(const Record& r);

// One parsed stock reply: "n,1,2,3" -> letter 'n', values {1,2,3}.
struct StockReply {
  char letter = 0;              // lower case
  std::vector<int32_t> values;  // the integer arguments (b: none, see text)
  std::string text;             // everything after "x," (for b)
};
// Parses one reply line (CR LF already removed; stray CR and spaces are
// tolerated). std::nullopt for banners, "Command not found" and garbage.
std::optional<StockReply> ParseStockReply(const std::string& line);

// Records -> LinkEvents. Deterministic: the same Records in the same order
// give the same events. Holds the latest stock N values between H replies.
class RecordAssembler {
 public:
  // The event a record yields, if any: kRxFrame -> Received; kRxLine (h, o)
  // -> Received with a synthesised TELEMETRY or AMBIENT; kEvent session
  // up/down -> SessionUp/SessionDown; everything else -> std::nullopt.
  std::optional<LinkEvent> Assemble(const Record& r);
  // The event of a received frame the caller has already decoded into m:
  // the same event Assemble() gives for that frame's kRxFrame record, so a
  // live link decodes each frame once and a replay decodes it from the log.
  LinkEvent AssembleReceived(const Message& m);
  void Reset();

 private:
  uint32_t last_robot_t_ms_ = 0;
  uint16_t stock_ir_[KHEP_IR_COUNT] = {};
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_RECORD_HPP_
