// Typed messages over the C codec of common/include/khep/proto.h.
//
// proto.h stays the single source of truth: every type, id and field list
// here is expanded from its X-macro tables, so the C++ side cannot drift
// from the firmware. A Message is a std::variant of the generated C structs
// (struct khep_telemetry, ...); MessageTraits<T> gives each its id, name,
// direction and the C pack/unpack functions. Nothing here allocates on the
// per-frame path and nothing throws: malformed input yields std::nullopt.
#ifndef KHEP_HOST_LINK_PROTOCOL_HPP_
#define KHEP_HOST_LINK_PROTOCOL_HPP_

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "khep/proto.h"

namespace khep::link {

// Per-message compile-time facts and the C codec behind them.
template <typename T>
struct MessageTraits;

#define KHEP_X_TRAITS(id_, NAME, name, dir_, len_, seed_)                 \
  template <>                                                             \
  struct MessageTraits<::khep_##name> {                                   \
    static constexpr uint8_t kId = id_;                                   \
    static constexpr const char* kName = #NAME;                           \
    static constexpr int kDir = dir_;                                     \
    static constexpr uint8_t kMaxLen = len_;                              \
    static size_t Pack(const ::khep_##name& m, uint8_t* buf) {            \
      return ::khep_##name##_pack(&m, buf);                               \
    }                                                                     \
    static int Unpack(::khep_##name* m, const uint8_t* buf, size_t len) { \
      return ::khep_##name##_unpack(m, buf, len);                         \
    }                                                                     \
  };
KHEP_MSGS(KHEP_X_TRAITS)
#undef KHEP_X_TRAITS

// Every message of the table, in table order (TEXT last, as in KHEP_MSGS).
#define KHEP_X_TYPE(id_, NAME, name, dir_, len_, seed_) ::khep_##name,
using Message = std::variant<KHEP_FIXED_MSGS(KHEP_X_TYPE)::khep_text>;
#undef KHEP_X_TYPE

// Wire id, upper-case name and direction (KHEP_DIR_*) of a message.
uint8_t IdOf(const Message& m);
const char* NameOf(const Message& m);
int DirOf(const Message& m);

// Decodes a payload of len bytes as message id. std::nullopt when the id is
// unknown or len is wrong for it (the C unpack's KHEP_ESHORT).
std::optional<Message> Decode(uint8_t id, const uint8_t* payload, size_t len);
inline std::optional<Message> Decode(const ::khep_frame& f) {
  return Decode(f.id, f.payload, f.len);
}

// Packs the payload of m into buf (KHEP_MAX_PAYLOAD bytes); returns its
// length.
size_t PackPayload(const Message& m, uint8_t* buf);

// One encoded frame, held by value (at most KHEP_MAX_FRAME bytes).
struct EncodedFrame {
  std::array<uint8_t, KHEP_MAX_FRAME> bytes{};
  size_t size = 0;
  const uint8_t* data() const { return bytes.data(); }
};

// Encodes m as a complete frame (marker, length, seq, id, payload, CRC)
// with the C frame encoder. Cannot fail for a Message built from the table
// (TEXT is clamped to KHEP_TEXT_MAX by its C pack function).
EncodedFrame Encode(const Message& m, uint8_t seq);

// True when a and b are the same message with the same field values
// (compares the packed payloads, so padding never matters).
bool SameMessage(const Message& a, const Message& b);

// One field of a message: its name from the table and its value(s)
// (arrays give all elements; TEXT gives "len" and "text", the latter one
// value per byte).
struct FieldValue {
  const char* name;
  std::vector<int64_t> values;
};
// The fields of m in table order.
std::vector<FieldValue> Fields(const Message& m);

// "TELEMETRY t_ms=20 left_pulses=3 ... ir=[1,2,...]": the fields in table
// order, for logs, diagnostics and test failure messages.
std::string ToString(const Message& m);

// Byte-at-a-time stream decoder over struct khep_parser. Owns its parser
// state; the counters (rx_ok, rx_bad_crc, ...) only grow until Reset() or
// ResetCounters().
class FrameDecoder {
 public:
  FrameDecoder() { Reset(); }
  void Reset() { khep_parser_init(&parser_); }

  // Feeds len bytes, calling on_frame(const khep_frame&) for each valid
  // frame in stream order (including frames found by rescanning the bytes
  // of a rejected one). Returns the number of frames delivered.
  template <typename OnFrame>
  size_t Feed(const uint8_t* data, size_t len, OnFrame&& on_frame) {
    using Fn = std::remove_reference_t<OnFrame>;
    return khep_parse_buffer(
        &parser_, data, len, [](const ::khep_frame* f, void* ctx) { (*static_cast<Fn*>(ctx))(*f); },
        const_cast<void*>(static_cast<const void*>(&on_frame)));
  }

  const ::khep_parser& counters() const { return parser_; }
  // Zeroes the counters, keeping the frame being assembled.
  void ResetCounters() {
    parser_.rx_ok = parser_.rx_bad_crc = parser_.rx_bad_len = 0;
    parser_.rx_unknown_id = parser_.rx_seq_gaps = parser_.rx_skipped = 0;
  }

 private:
  ::khep_parser parser_;
};

}  // namespace khep::link

#endif  // KHEP_HOST_LINK_PROTOCOL_HPP_
