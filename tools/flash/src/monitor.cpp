// Program output decoding (see khep/flash/monitor.hpp).
#include "khep/flash/monitor.hpp"

#include <cstdio>
#include <optional>
#include <variant>

#include "kbios_codes.h"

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

struct KernelCall {
  unsigned trap;
  unsigned code;
  const char* name;
  int confidence;
};

#define KHEP_X_CALL(trap, code, name, nargs, conf, src) {trap, code, #name, conf},
constexpr KernelCall kKernelCalls[] = {KHEP_K2_BIOS_CALLS(KHEP_X_CALL)};
#undef KHEP_X_CALL

const char* ConfidenceName(int c) {
  switch (c) {
    case KHEP_K2_CONFIRMED:
      return "CONFIRMED";
    case KHEP_K2_INFERRED:
      return "INFERRED";
    case KHEP_K2_GUESSED:
      return "GUESSED";
  }
  return "?";
}

const KernelCall* FindCall(unsigned trap, unsigned code) {
  for (const KernelCall& c : kKernelCalls) {
    if (c.trap == trap && c.code == code) return &c;
  }
  return nullptr;
}

const char* KtestStatusName(unsigned s) {
  switch (s) {
    case KHEP_KTEST_OK:
      return "OK";
    case KHEP_KTEST_SKIPPED:
      return "SKIPPED";
    case KHEP_KTEST_FAILED:
      return "FAILED";
    case KHEP_KTEST_DONE:
      return "DONE";
  }
  return "status ?";
}

}  // namespace

std::string DescribeKtest(const ::khep_ktest& k) {
  char buf[160];
  if (k.status == KHEP_KTEST_DONE) {
    std::snprintf(buf, sizeof buf, "KTEST DONE: %ld lines before this one",
                  static_cast<long>(k.result));
    return buf;
  }
  if (k.trap == 0xFF && (k.fn_code & 0xFF00) == 0x4300) {
    std::snprintf(buf, sizeof buf, "KTEST IR block word %2u: %-7s 0x%08lx (%ld)", k.fn_code & 0xFFu,
                  KtestStatusName(k.status),
                  static_cast<unsigned long>(static_cast<uint32_t>(k.result)),
                  static_cast<long>(k.result));
    return buf;
  }
  const KernelCall* c = FindCall(k.trap, k.fn_code);
  std::snprintf(buf, sizeof buf, "KTEST trap #%u 0x%02X %-22s %-9s %-7s result %ld",
                static_cast<unsigned>(k.trap), static_cast<unsigned>(k.fn_code),
                c ? c->name : "(not in kbios_codes.h)", c ? ConfidenceName(c->confidence) : "",
                KtestStatusName(k.status), static_cast<long>(k.result));
  return buf;
}

std::string BoardName(unsigned board) {
  switch (board) {
    case KHEP_BOARD_KHEPERA2:
      return "khepera2";
    case KHEP_BOARD_SIM:
      return "sim";
    case KHEP_BOARD_FAKE:
      return "fake";
  }
  return "board " + std::to_string(board);
}

std::string BootReasonName(unsigned reason) {
  switch (reason) {
    case KHEP_BOOT_POWER_ON:
      return "power-on";
    case KHEP_BOOT_REQUEST:
      return "request";
  }
  return "reason " + std::to_string(reason);
}

std::string DescribeHello(const ::khep_hello& h) {
  std::string s = "HELLO protocol " + std::to_string(h.proto_version);
  s += h.proto_version == KHEP_PROTO_VERSION
           ? " (ours)"
           : " (ours is " + std::to_string(KHEP_PROTO_VERSION) + ")";
  s +=
      ", firmware " + std::to_string(h.fw_version >> 8) + "." + std::to_string(h.fw_version & 0xFF);
  s += ", board " + BoardName(h.board);
  s += ", boot " + BootReasonName(h.boot_reason);
  s += ", schema " + Hex32(h.schema_hash);
  s += h.schema_hash == KHEP_SCHEMA_HASH ? " (matches)"
                                         : " (MISMATCH: ours is " + Hex32(KHEP_SCHEMA_HASH) + ")";
  return s;
}

void ProgramMonitor::Feed(const uint8_t* data, size_t n, uint64_t elapsed_ms) {
  bytes_ += n;
  for (size_t i = 0; i < n && raw_.size() < kRawKeep; i++) {
    raw_.push_back(static_cast<char>(data[i]));
  }
  decoder_.Feed(data, n, [this, elapsed_ms](const ::khep_frame& f) { OnFrame(f, elapsed_ms); });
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
    hello_matches_ = h->proto_version == KHEP_PROTO_VERSION && h->schema_hash == KHEP_SCHEMA_HASH;
    out_ << stamp << DescribeHello(*h) << "\n";
    return;
  }
  if (std::holds_alternative<::khep_info>(*m)) info_seen_ = true;
  if (const auto* k = std::get_if<::khep_ktest>(&*m)) {
    SelfTestTally& st = self_test_;
    if (k->status == KHEP_KTEST_DONE) {
      st.done = true;
      st.done_calls = k->result;
    } else {
      st.ok += k->status == KHEP_KTEST_OK;
      st.skipped += k->status == KHEP_KTEST_SKIPPED;
      st.failed += k->status == KHEP_KTEST_FAILED;
      const KernelCall* c = FindCall(k->trap, k->fn_code);
      st.guessed_called += k->status == KHEP_KTEST_OK && c && c->confidence == KHEP_K2_GUESSED;
    }
    out_ << stamp << DescribeKtest(*k) << "\n";
    return;
  }
  if (const auto* a = std::get_if<::khep_ack>(&*m)) {
    if (a->id == KHEP_MSG_SELF_TEST) self_test_.acked = true;
  }
  if (const auto* n = std::get_if<::khep_nack>(&*m)) {
    if (n->id == KHEP_MSG_SELF_TEST) self_test_.nacked = true;
  }
  if (const auto* t = std::get_if<::khep_text>(&*m)) {
    out_ << stamp << "TEXT: " << std::string(t->text, t->len) << "\n";
    return;
  }
  const bool stream =
      std::holds_alternative<::khep_telemetry>(*m) || std::holds_alternative<::khep_ambient>(*m);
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
    out_ << "no khep frames; raw output" << (bytes_ > raw_.size() ? " (start)" : "") << ":\n"
         << Escaped(raw_) << "\n";
  }
}

}  // namespace khep::flash
