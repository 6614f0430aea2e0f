// ReplayLink: a .klog as a LinkInterface. It yields the events of the
// recorded run, in order and as fast as the caller takes them, by running
// the recorded Records through the same RecordAssembler the live
// SerialLink used, so the pipeline sees exactly what it saw live.
// Commands the pipeline sends are counted and dropped (the recorded run's
// own commands are in the log as kTxFrame / kTxLine records).
// Operator key records (input_record.hpp) yield no link event: the record
// hook sees them at their place (app::ReplayLogInto gives them to the
// pipeline there).
#ifndef KHEP_HOST_LOG_REPLAY_LINK_HPP_
#define KHEP_HOST_LOG_REPLAY_LINK_HPP_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "khep/link/link.hpp"
#include "khep/link/record.hpp"
#include "khep/log/klog.hpp"

namespace khep::log {

class ReplayLink final : public link::LinkInterface {
 public:
  // Takes an opened reader (positioned at its first record).
  explicit ReplayLink(KlogReader reader);

  // The next event; std::nullopt only when the log is exhausted or its
  // kShutdown kBegin record is reached (timeout is ignored: a replay never
  // waits).
  std::optional<link::LinkEvent> Poll(int timeout_ms) override;
  bool Send(const link::Message& m) override;
  bool StopWheels(int timeout_ms) override;
  bool AtEnd() const override { return at_end_; }
  const std::string& error() const override { return error_; }
  // Counts of the replayed records (rx_frames, tx_frames, sessions, ...)
  // and, from the last kStats record, the recorded run's error counters.
  const link::LinkStats& stats() const override { return stats_; }

  // Called with every record as it is replayed (before its event).
  void set_record_hook(std::function<void(const link::Record&)> hook) { hook_ = std::move(hook); }
  uint64_t sent() const { return sent_; }
  const KlogReader& reader() const { return reader_; }

 private:
  KlogReader reader_;
  link::RecordAssembler assembler_;
  link::LinkStats stats_;
  std::function<void(const link::Record&)> hook_;
  std::string error_;
  uint64_t sent_ = 0;
  bool at_end_ = false;
};

// Parses a kStats text ("rx_frames=3 tx_frames=4 ...") back into counters.
link::LinkStats ParseStatsText(const std::string& text);

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_REPLAY_LINK_HPP_
