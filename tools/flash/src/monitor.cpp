// Program output decoding (see khep/flash/monitor.hpp).
#include "khep/flash/monitor.hpp"

#include <cstdio>
#include <optional>
#include <variant>

namespace khep::flash {
namespace {

constexpr size_t kRawKeep = 2048;  // bytes kept for the no-frame dump

std::string Hex32(uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

std::string Escaped(const std::string& s) {
  std::string out;
  for (unsigned char c : s) {
    if (c == '\n') {
      out += "\\n\n";
    } else if (c >= 0x20 && c < 0x7F && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  return out;
}

}  // namespace

std::string BoardName(unsigned board) {
  switch (board) {
    case KHEP_BOARD_KHEPERA2: return "khepera2";
    case KHEP_BOARD_SIM: return "sim";
    case KHEP_BOARD_FAKE: return "fake";
  }
  return "board " + std::to_string(board);
}

std::string BootReasonName(unsigned reason) {
  switch (reason) {
    case KHEP_BOOT_POWER_ON: return "power-on";
    case KHEP_BOOT_REQUEST: return "request";
  }
  return "reason " + std::to_string(reason);
}

std::string DescribeHello(const ::khep_hello& h) {
  std::string s = "HELLO protocol " + std::to_string(h.proto_version);
  s += h.proto_version == KHEP_PROTO_VERSION
           ? " (ours)"
           : " (ours is " + std::to_string(KHEP_PROTO_VERSION) + ")";
  s += ", firmware " + std::to_string(h.fw_version >> 8) + "." +
       std::to_string(h.fw_version & 0xFF);
  s += ", board " + BoardName(h.board);
  s += ", boot " + BootReasonName(h.boot_reason);
  s += ", schema " + Hex32(h.schema_hash);
  s += h.schema_hash == KHEP_SCHEMA_HASH
           ? " (matches)"
           : " (MISMATCH: ours is " + Hex32(KHEP_SCHEMA_HASH) + ")";
  return s;
}

void ProgramMonitor::Feed(const uint8_t* data, size_t n, uint64_t elapsed_ms) {
  bytes_ += n;
  for (size_t i = 0; i < n && raw_.size() < kRawKeep; i++) {
    raw_.push_back(static_cast<char>(data[i]));
  }
  decoder_.Feed(data, n, [this, elapsed_ms](const ::khep_frame& f) {
    OnFrame(f, elapsed_ms);
  });
}

void ProgramMonitor::OnFrame(const ::khep_frame& f, uint64_t elapsed_ms) {
  frames_++;
  std::optional<link::Message> m = link::Decode(f);
  const std::string name = m ? link::NameOf(*m) : "id " + std::to_string(f.id);
  const size_t count = ++counts_[name];
  char stamp[32];
  std::snprintf(stamp, sizeof stamp, "[%6.3f s] ", static_cast<double>(elapsed_ms) / 1000.0);
  if (!m) {
    out_ << stamp << "frame with unknown id " << static_cast<int>(f.id) << "\n";
    return;
  }
  if (const auto* h = std::get_if<::khep_hello>(&*m)) {
    hello_seen_ = true;
    hello_matches_ = h->proto_version == KHEP_PROTO_VERSION &&
                     h->schema_hash == KHEP_SCHEMA_HASH;
    out_ << stamp << DescribeHello(*h) << "\n";
    return;
  }
  if (const auto* t = std::get_if<::khep_text>(&*m)) {
    out_ << stamp << "TEXT: " << std::string(t->text, t->len) << "\n";
    return;
  }
  const bool stream = std::holds_alternative<::khep_telemetry>(*m) ||
                      std::holds_alternative<::khep_ambient>(*m);
  if (stream && count > static_cast<size_t>(stream_lines_)) return;
  out_ << stamp << link::ToString(*m) << "\n";
  if (stream && count == static_cast<size_t>(stream_lines_)) {
    out_ << stamp << "(further " << name << " frames only counted)\n";
  }
}

void ProgramMonitor::Finish() {
  const ::khep_parser& c = decoder_.counters();
  out_ << "program output: " << bytes_ << " bytes, " << frames_ << " frames";
  for (const auto& [name, n] : counts_) out_ << ", " << name << " " << n;
  out_ << "; bad crc " << c.rx_bad_crc << ", bad len " << c.rx_bad_len << "\n";
  if (frames_ == 0 && !raw_.empty()) {
    out_ << "no khep frames; raw output" << (bytes_ > raw_.size() ? " (start)" : "")
         << ":\n" << Escaped(raw_) << "\n";
  }
}

}  // namespace khep::flash
