// Operator input in the .klog: a key pressed on khepd's terminal (space:
// "food here", as the 2016 system had). It is an input to the pipeline
// like a frame, so it is logged at its place among the frames and a replay
// feeds it back at the same place.
//
// Stored as a kEvent record whose data[0] is kInputEventType (7, next after
// link::EventType's 1..6), data[1] an InputKind, data[2..] its payload:
//   kKey   one byte, the key as read from the terminal (' ' for space)
//          or given by the view's buttons (kPauseKey, kResumeKey).
// No robot time (the press happens on the host); host time as every record.
// Why a kEvent type and not a new RecordKind: readers before this one
// refuse record kinds above 5 as damage, while link::EventTypeOf() returns
// nothing for an unknown event type, so an older khepd skips the record
// (log info counts it, replay ignores it) and the format version stays 1:
// logs written before, without such records, read as they always did.
#ifndef KHEP_HOST_LOG_INPUT_RECORD_HPP_
#define KHEP_HOST_LOG_INPUT_RECORD_HPP_

#include <cstdint>
#include <optional>

#include "khep/link/record.hpp"

namespace khep::log {

// data[0] of an input kEvent record. Never renumber; link::EventType
// reserves this value.
inline constexpr uint8_t kInputEventType = link::kOperatorInputEventType;

// data[1] of an input record. Never renumber.
enum class InputKind : uint8_t {
  kKey = 1,
};

// The key the operator presses for "food here".
inline constexpr uint8_t kFoodKey = ' ';
// The view's Pause and Resume buttons, logged as keys (the terminal does
// not read them).
inline constexpr uint8_t kPauseKey = 'p';
inline constexpr uint8_t kResumeKey = 'r';

link::Record MakeKeyRecord(uint8_t key, uint64_t host_us);
// The key of a kKey input record; std::nullopt for any other record.
std::optional<uint8_t> KeyOf(const link::Record& r);

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_INPUT_RECORD_HPP_
