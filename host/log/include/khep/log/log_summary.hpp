// `khepd log info`: what a .klog holds, counted from its records alone.
#ifndef KHEP_HOST_LOG_LOG_SUMMARY_HPP_
#define KHEP_HOST_LOG_LOG_SUMMARY_HPP_

#include <cstdint>
#include <map>
#include <string>

#include "khep/link/link.hpp"
#include "khep/log/klog.hpp"

namespace khep::log {

struct DirectionCount {
  uint64_t rx = 0;  // robot to host
  uint64_t tx = 0;  // host to robot
};

struct LogSummary {
  std::string path;
  uint64_t bytes = 0;
  KlogHeader header;
  uint64_t records = 0;
  // Binary messages by name ("TELEMETRY"); stock lines as "stock D", ...
  std::map<std::string, DirectionCount> by_message;
  uint64_t telemetry = 0;          // TELEMETRY frames (or stock H replies)
  uint64_t telemetry_span_ms = 0;  // robot time covered, summed per session
  uint64_t telemetry_missing = 0;  // periods without TELEMETRY, robot time
  uint64_t host_span_us = 0;       // first to last record, host time
  uint64_t sessions = 0;
  uint64_t disconnects = 0;
  uint64_t gap_ms_total = 0;  // host time without a session
  uint64_t max_gap_ms = 0;
  uint64_t faults = 0;           // FAULT messages
  uint64_t watchdog_faults = 0;  // FAULT code WATCHDOG
  uint64_t notes = 0;            // kNote records (port errors, ...)
  uint64_t key_presses = 0;      // operator key records (input_record.hpp)
  std::string protocols;         // "binary", "stock", "binary,stock"
  bool has_stats = false;
  link::LinkStats stats;  // the last kStats record
  bool has_fw_stats = false;
  ::khep_stats fw_stats{};  // the last STATS from the firmware
  bool has_shutdown = false;
  bool shutdown_confirmed = false;
  KlogDamage damage;

  uint64_t segments = 0;  // stretches of one robot clock

  // TELEMETRY intervals per second of robot time (count - 1 per segment).
  double telemetry_hz() const {
    return telemetry_span_ms ? 1000.0 * static_cast<double>(telemetry - segments) /
                                   static_cast<double>(telemetry_span_ms)
                             : 0.0;
  }
};

// Reads every record of r (from its start).
LogSummary Summarise(KlogReader& r);

// The `khepd log info` text: one "key: value" per line.
std::string FormatSummary(const LogSummary& s);

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_LOG_SUMMARY_HPP_
