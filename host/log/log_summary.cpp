#include "khep/log/log_summary.hpp"

#include <cstdio>
#include <sstream>

#include "khep/link/record.hpp"
#include "khep/log/input_record.hpp"
#include "khep/log/replay_link.hpp"

namespace khep::log {
namespace {

// One stretch of telemetry on one robot clock.
struct Segment {
  bool open = false;
  uint32_t first_t = 0;
  uint32_t last_t = 0;
  uint64_t count = 0;
  std::map<uint32_t, uint64_t> intervals;  // robot-time gap -> how often
};

// Frames missing in a segment: the period is its most common interval
// (SET_STREAM may change it mid-run; earlier, shorter gaps then count as
// nothing missing), and a gap of k periods lost k - 1 frames.
uint64_t Missing(const Segment& seg) {
  uint32_t period = 0;
  uint64_t best = 0;
  for (const auto& [dt, n] : seg.intervals) {
    if (n > best && dt > 0) {
      best = n;
      period = dt;
    }
  }
  uint64_t missing = 0;
  for (const auto& [dt, n] : seg.intervals) {
    if (period && dt > period + period / 2) {
      missing += n * ((dt + period / 2) / period - 1);
    }
  }
  return missing;
}

}  // namespace

LogSummary Summarise(KlogReader& reader) {
  LogSummary s;
  s.path = reader.path();
  s.bytes = reader.size_bytes();
  s.header = reader.header();
  reader.Rewind();
  link::RecordAssembler assembler;
  Segment seg;
  bool have_first = false;
  uint64_t first_us = 0;
  uint64_t last_us = 0;
  bool saw_binary = false;
  bool saw_stock = false;

  auto close_segment = [&]() {
    if (seg.open && seg.count > 0) {
      s.telemetry_span_ms += seg.last_t - seg.first_t;
      s.telemetry_missing += Missing(seg);
      s.segments++;
    }
    seg = Segment{};
  };

  while (std::optional<link::Record> r = reader.Next()) {
    s.records++;
    if (!have_first) {
      first_us = r->host_us;
      have_first = true;
    }
    last_us = r->host_us;
    switch (r->kind) {
      case link::RecordKind::kRxFrame:
      case link::RecordKind::kTxFrame: {
        std::optional<::khep_frame> f = link::FrameOf(*r);
        const char* name = f ? khep_msg_name(f->id) : nullptr;
        DirectionCount& c = s.by_message[name ? name : "unknown"];
        (r->kind == link::RecordKind::kRxFrame ? c.rx : c.tx)++;
        break;
      }
      case link::RecordKind::kRxLine:
      case link::RecordKind::kTxLine: {
        std::string key = "stock ";
        if (r->data.empty()) {
          key += "(empty)";
        } else if (r->kind == link::RecordKind::kRxLine) {
          std::optional<link::StockReply> reply =
              link::ParseStockReply(std::string(r->data.begin(), r->data.end()));
          key += reply ? std::string(1, static_cast<char>(reply->letter - 'a' + 'A'))
                       : std::string("(other)");
        } else {
          key += std::string(1, static_cast<char>(r->data[0]));
        }
        DirectionCount& c = s.by_message[key];
        (r->kind == link::RecordKind::kRxLine ? c.rx : c.tx)++;
        break;
      }
      case link::RecordKind::kEvent: {
        std::optional<link::EventType> t = link::EventTypeOf(*r);
        if (t == link::EventType::kStats) {
          s.has_stats = true;
          s.stats = ParseStatsText(link::EventText(*r));
        } else if (t == link::EventType::kNote) {
          s.notes++;
        } else if (KeyOf(*r)) {
          s.key_presses++;
        } else if (std::optional<link::ShutdownPhase> ph = link::ShutdownPhaseOf(*r)) {
          if (*ph != link::ShutdownPhase::kBegin) {
            s.has_shutdown = true;
            s.shutdown_confirmed = *ph == link::ShutdownPhase::kConfirmed;
          }
        }
        break;
      }
    }
    std::optional<link::LinkEvent> e = assembler.Assemble(*r);
    if (!e) {
      continue;
    }
    if (const auto* up = std::get_if<link::SessionUp>(&*e)) {
      close_segment();
      s.sessions++;
      s.gap_ms_total += up->gap_ms;
      if (up->gap_ms > s.max_gap_ms) s.max_gap_ms = up->gap_ms;
      (up->protocol == link::Protocol::kStock ? saw_stock : saw_binary) = true;
    } else if (std::holds_alternative<link::SessionDown>(*e)) {
      close_segment();
      s.disconnects++;
    } else if (const auto* rx = std::get_if<link::Received>(&*e)) {
      if (const auto* st = std::get_if<::khep_stats>(&rx->message)) {
        s.has_fw_stats = true;
        s.fw_stats = *st;
      } else if (const auto* f = std::get_if<::khep_fault>(&rx->message)) {
        s.faults++;
        if (f->code == KHEP_FAULT_WATCHDOG) s.watchdog_faults++;
      } else if (const auto* tel = std::get_if<::khep_telemetry>(&rx->message)) {
        s.telemetry++;
        if (seg.open && tel->t_ms < seg.last_t) {
          close_segment();  // the robot clock restarted
        }
        if (!seg.open) {
          seg.open = true;
          seg.first_t = tel->t_ms;
        } else if (!rx->stock) {  // stock: host time, no fixed period
          seg.intervals[tel->t_ms - seg.last_t]++;
        }
        seg.last_t = tel->t_ms;
        seg.count++;
      }
    }
  }
  close_segment();
  s.host_span_us = have_first ? last_us - first_us : 0;
  s.damage = reader.damage();
  s.protocols = saw_binary && saw_stock ? "binary,stock"
                : saw_binary            ? "binary"
                : saw_stock             ? "stock"
                                        : "none";
  return s;
}

std::string FormatSummary(const LogSummary& s) {
  std::ostringstream out;
  char buf[128];
  out << "log: " << s.path << "\n";
  out << "bytes: " << s.bytes << "\n";
  std::snprintf(buf, sizeof(buf), "0x%08x", s.header.schema_hash);
  out << "format: klog v" << s.header.format_version << ", written by protocol v"
      << s.header.proto_version << " schema " << buf << "\n";
  out << "records: " << s.records << "\n";
  std::snprintf(buf, sizeof(buf), "%.3f", static_cast<double>(s.host_span_us) / 1e6);
  out << "duration_host_s: " << buf << "\n";
  std::snprintf(buf, sizeof(buf), "%.3f", static_cast<double>(s.telemetry_span_ms) / 1e3);
  out << "duration_robot_s: " << buf << "\n";
  out << "protocol: " << s.protocols << "\n";
  out << "sessions: " << s.sessions << "\n";
  out << "disconnects: " << s.disconnects << "\n";
  out << "gap_ms_total: " << s.gap_ms_total << "\n";
  out << "gap_ms_max: " << s.max_gap_ms << "\n";
  out << "telemetry: " << s.telemetry << "\n";
  std::snprintf(buf, sizeof(buf), "%.2f", s.telemetry_hz());
  out << "telemetry_rate_hz: " << buf << " (robot time)\n";
  out << "telemetry_missing: " << s.telemetry_missing << "\n";
  out << "key_presses: " << s.key_presses << "\n";
  out << "frames:\n";
  for (const auto& [name, c] : s.by_message) {
    std::snprintf(buf, sizeof(buf), "  %-16s rx %8llu  tx %8llu\n", name.c_str(),
                  static_cast<unsigned long long>(c.rx), static_cast<unsigned long long>(c.tx));
    out << buf;
  }
  out << "errors:\n";
  if (s.has_stats) {
    const link::LinkStats& t = s.stats;
    out << "  crc: " << t.rx_bad_crc << "\n";
    out << "  bad_length: " << t.rx_bad_len << "\n";
    out << "  unknown_id: " << t.rx_unknown_id << "\n";
    out << "  seq_gaps: " << t.rx_seq_gaps << "\n";
    out << "  bytes_skipped: " << t.rx_skipped << "\n";
    out << "  nacks: " << t.nacks << "\n";
    out << "  retries: " << t.retries << "\n";
    out << "  commands_failed: " << t.cmd_failed << "\n";
    out << "  stock_stray_lines: " << t.stock_stray << "\n";
    out << "  stock_timeouts: " << t.stock_timeouts << "\n";
  } else {
    out << "  (no link statistics recorded)\n";
  }
  out << "  faults: " << s.faults << " (watchdog " << s.watchdog_faults << ")\n";
  out << "  log_torn_tail_bytes: " << s.damage.torn_tail_bytes << "\n";
  out << "  log_corrupt_records: " << s.damage.corrupt_records << "\n";
  if (s.has_fw_stats) {
    const ::khep_stats& f = s.fw_stats;
    out << "firmware_link: rx_ok " << f.rx_ok << ", crc " << f.rx_bad_crc << ", bad_length "
        << f.rx_bad_len << ", unknown_id " << f.rx_unknown_id << ", seq_gaps " << f.rx_seq_gaps
        << ", bytes_skipped " << f.rx_skipped << ", tx_drops " << f.tx_drops << ", watchdog_trips "
        << f.watchdog_trips << "\n";
  }
  if (s.has_stats && s.stats.rtt.n) {
    std::snprintf(buf, sizeof(buf), "%.2f / %.2f / %.2f",
                  static_cast<double>(s.stats.rtt.min_us) / 1e3,
                  static_cast<double>(s.stats.rtt.mean_us()) / 1e3,
                  static_cast<double>(s.stats.rtt.max_us) / 1e3);
    out << "rtt_ms_min_mean_max: " << buf << " (n " << s.stats.rtt.n << ")\n";
  }
  out << "shutdown: "
      << (!s.has_shutdown        ? "not recorded (killed?)"
          : s.shutdown_confirmed ? "wheels stopped, confirmed"
                                 : "stop NOT confirmed")
      << "\n";
  return out.str();
}

}  // namespace khep::log
