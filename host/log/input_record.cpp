#include "khep/log/input_record.hpp"

namespace khep::log {

link::Record MakeKeyRecord(uint8_t key, uint64_t host_us) {
  link::Record r;
  r.kind = link::RecordKind::kEvent;
  r.host_us = host_us;
  r.data = {kInputEventType, static_cast<uint8_t>(InputKind::kKey), key};
  return r;
}

std::optional<uint8_t> KeyOf(const link::Record& r) {
  if (r.kind != link::RecordKind::kEvent || r.data.size() != 3 || r.data[0] != kInputEventType ||
      r.data[1] != static_cast<uint8_t>(InputKind::kKey)) {
    return std::nullopt;
  }
  return r.data[2];
}

}  // namespace khep::log
