#include "khep/link/link.hpp"

#include <sstream>
#include <type_traits>

namespace khep::link {

const char* ProtocolName(Protocol p) {
  switch (p) {
    case Protocol::kAuto:
      return "auto";
    case Protocol::kBinary:
      return "binary";
    case Protocol::kStock:
      return "stock";
  }
  return "?";
}

std::optional<Protocol> ParseProtocol(const std::string& s) {
  if (s == "auto") return Protocol::kAuto;
  if (s == "binary") return Protocol::kBinary;
  if (s == "stock") return Protocol::kStock;
  return std::nullopt;
}

std::string ToString(const LinkEvent& e) {
  std::ostringstream out;
  std::visit(
      [&out](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, SessionUp>) {
          out << "session up: " << ProtocolName(v.protocol);
          if (v.protocol == Protocol::kBinary) {
            out << " proto v" << v.hello.proto_version << " fw 0x" << std::hex << v.hello.fw_version
                << " schema 0x" << v.hello.schema_hash << std::dec << " board " << +v.hello.board;
          } else {
            out << " " << v.version;
          }
          if (v.gap_ms) {
            out << " after a gap of " << v.gap_ms << " ms";
          }
        } else if constexpr (std::is_same_v<T, SessionDown>) {
          out << "session down: " << v.reason;
        } else {
          out << "rx t=" << v.robot_t_ms << (v.stock ? " (stock) " : " ")
              << link::ToString(v.message);
        }
      },
      e);
  return out.str();
}

void RttStats::Add(uint64_t us) {
  if (n == 0 || us < min_us) min_us = us;
  if (us > max_us) max_us = us;
  last_us = us;
  sum_us += us;
  n++;
}

std::string LinkStats::ToString() const {
  std::ostringstream out;
  out << "rx_bytes=" << rx_bytes << " tx_bytes=" << tx_bytes << " rx_frames=" << rx_frames
      << " rx_accepted_bytes=" << rx_accepted_bytes << " garbage_bytes=" << garbage_bytes()
      << " tx_frames=" << tx_frames << " rx_bad_crc=" << rx_bad_crc << " rx_bad_len=" << rx_bad_len
      << " rx_unknown_id=" << rx_unknown_id << " rx_seq_gaps=" << rx_seq_gaps
      << " rx_skipped=" << rx_skipped << " acks=" << acks << " nacks=" << nacks
      << " retries=" << retries << " cmd_failed=" << cmd_failed << " pings=" << pings
      << " pongs=" << pongs << " stock_stray=" << stock_stray
      << " stock_stray_bytes=" << stock_stray_bytes << " stock_timeouts=" << stock_timeouts
      << " sessions=" << sessions << " disconnects=" << disconnects
      << " reopen_attempts=" << reopen_attempts << " reopens=" << reopens << " resyncs=" << resyncs
      << " silences=" << silences << " silence_stops=" << silence_stops
      << " down_ms_total=" << down_ms_total << " last_gap_ms=" << last_gap_ms
      << " last_reconnect_ms=" << last_reconnect_ms << " rtt_n=" << rtt.n
      << " rtt_min_us=" << rtt.min_us << " rtt_mean_us=" << rtt.mean_us()
      << " rtt_max_us=" << rtt.max_us << " errors=" << errors();
  return out.str();
}

std::string LinkStats::DamageText() const {
  std::vector<std::string> parts;
  auto count = [&parts](uint64_t n, const char* what) {
    if (n) parts.push_back(std::to_string(n) + " " + what);
  };
  count(rx_bad_crc, "frames failed their CRC (not acted on)");
  count(rx_bad_len, "frames of a bad length");
  count(rx_unknown_id, "frames of an unknown id");
  count(rx_seq_gaps, "frames lost (sequence gaps)");
  count(nacks, "commands refused (NACK)");
  count(cmd_failed, "commands given up after retries");
  count(stock_timeouts, "stock replies missing");
  count(silences, "silences (wheels stopped)");
  count(reopens, "port reopens");
  count(resyncs, "sessions resumed");
  if (parts.empty()) return "";
  std::ostringstream out;
  for (size_t i = 0; i < parts.size(); ++i) out << (i ? ", " : "") << parts[i];
  out << "; " << garbage_bytes() << " bytes outside accepted frames";
  if (down_ms_total) out << "; " << down_ms_total << " ms without a session";
  return out.str();
}

}  // namespace khep::link
