#include "khep/log/replay_link.hpp"

#include <cstdlib>
#include <sstream>
#include <utility>

namespace khep::log {

link::LinkStats ParseStatsText(const std::string& text) {
  link::LinkStats s;
  std::istringstream in(text);
  std::string kv;
  while (in >> kv) {
    size_t eq = kv.find('=');
    if (eq == std::string::npos) {
      continue;
    }
    std::string k = kv.substr(0, eq);
    uint64_t v = std::strtoull(kv.c_str() + eq + 1, nullptr, 10);
#define KHEP_STAT(name) \
  if (k == #name) s.name = v
    KHEP_STAT(rx_bytes);
    KHEP_STAT(tx_bytes);
    KHEP_STAT(rx_frames);
    KHEP_STAT(tx_frames);
    KHEP_STAT(rx_bad_crc);
    KHEP_STAT(rx_bad_len);
    KHEP_STAT(rx_unknown_id);
    KHEP_STAT(rx_seq_gaps);
    KHEP_STAT(rx_skipped);
    KHEP_STAT(acks);
    KHEP_STAT(nacks);
    KHEP_STAT(retries);
    KHEP_STAT(cmd_failed);
    KHEP_STAT(pings);
    KHEP_STAT(pongs);
    KHEP_STAT(stock_stray);
    KHEP_STAT(stock_timeouts);
    KHEP_STAT(sessions);
    KHEP_STAT(disconnects);
    KHEP_STAT(reopen_attempts);
    KHEP_STAT(rx_accepted_bytes);
    KHEP_STAT(stock_stray_bytes);
    KHEP_STAT(reopens);
    KHEP_STAT(resyncs);
    KHEP_STAT(silences);
    KHEP_STAT(silence_stops);
    KHEP_STAT(down_ms_total);
    KHEP_STAT(last_gap_ms);
    KHEP_STAT(last_reconnect_ms);
#undef KHEP_STAT
    if (k == "rtt_n") s.rtt.n = v;
    if (k == "rtt_min_us") s.rtt.min_us = v;
    if (k == "rtt_max_us") s.rtt.max_us = v;
    if (k == "rtt_mean_us") s.rtt.sum_us = v * s.rtt.n;
  }
  return s;
}

ReplayLink::ReplayLink(KlogReader reader) : reader_(std::move(reader)) {}

std::optional<link::LinkEvent> ReplayLink::Poll(int timeout_ms) {
  (void)timeout_ms;
  while (!at_end_) {
    std::optional<link::Record> r = reader_.Next();
    if (!r) {
      at_end_ = true;
      break;
    }
    if (hook_) {
      hook_(*r);
    }
    if (link::ShutdownPhaseOf(*r) == link::ShutdownPhase::kBegin) {
      at_end_ = true;  // the recorded pipeline took nothing after this
      break;
    }
    if (link::EventTypeOf(*r) == link::EventType::kStats) {
      link::LinkStats recorded = ParseStatsText(link::EventText(*r));
      stats_.rx_bad_crc = recorded.rx_bad_crc;
      stats_.rx_bad_len = recorded.rx_bad_len;
      stats_.rx_unknown_id = recorded.rx_unknown_id;
      stats_.rx_seq_gaps = recorded.rx_seq_gaps;
      stats_.rx_skipped = recorded.rx_skipped;
      stats_.nacks = recorded.nacks;
      stats_.cmd_failed = recorded.cmd_failed;
      stats_.stock_timeouts = recorded.stock_timeouts;
      stats_.rtt = recorded.rtt;
    }
    if (r->kind == link::RecordKind::kRxFrame || r->kind == link::RecordKind::kRxLine) {
      stats_.rx_frames++;
      stats_.rx_bytes += r->data.size();
    } else if (r->kind == link::RecordKind::kTxFrame || r->kind == link::RecordKind::kTxLine) {
      stats_.tx_frames++;
      stats_.tx_bytes += r->data.size();
    }
    std::optional<link::LinkEvent> e = assembler_.Assemble(*r);
    if (!e) {
      continue;
    }
    if (const auto* up = std::get_if<link::SessionUp>(&*e)) {
      stats_.sessions++;
      stats_.last_gap_ms = up->gap_ms;
      stats_.down_ms_total += up->gap_ms;
    } else if (std::holds_alternative<link::SessionDown>(*e)) {
      stats_.disconnects++;
    }
    return e;
  }
  return std::nullopt;
}

bool ReplayLink::Send(const link::Message& m) {
  (void)m;
  sent_++;
  return true;
}

bool ReplayLink::StopWheels(int timeout_ms) {
  (void)timeout_ms;
  return true;
}

}  // namespace khep::log
