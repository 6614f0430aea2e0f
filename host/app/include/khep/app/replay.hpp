// `khepd replay`'s loop, shared with the map-only post-pass, log export,
// `khepd view` and the tests: every event of a .klog through a pipeline,
// with the operator's keys (log/input_record.hpp: food, pause, resume)
// given to it at their place among the events, as the run did.
#ifndef KHEP_HOST_APP_REPLAY_HPP_
#define KHEP_HOST_APP_REPLAY_HPP_

#include <cstdint>
#include <functional>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/link/link.hpp"
#include "khep/log/klog.hpp"
#include "khep/log/replay_link.hpp"

namespace khep::app {

// The replay one event at a time, for a caller that paces it (khepd view).
// *p must outlive it.
class LogReplayer {
 public:
  LogReplayer(log::KlogReader reader, Pipeline* p);
  LogReplayer(const LogReplayer&) = delete;
  LogReplayer& operator=(const LogReplayer&) = delete;
  // Feeds the next event (and the keys logged before it) to the pipeline;
  // the commands it returns are dropped. False at the log's end or its
  // shutdown mark.
  bool Step();
  // The recorded run's link counters, as far as replayed.
  const link::LinkStats& stats() const { return replay_.stats(); }
  const log::KlogDamage& damage() const { return replay_.reader().damage(); }
  // The log's bytes read so far.
  uint64_t offset() const { return replay_.reader().offset(); }

 private:
  log::ReplayLink replay_;
  Pipeline* p_;
  std::vector<link::Message> commands_;
};

// Feeds reader's records (from its current position) to *p until the log
// ends or its shutdown mark; the commands p returns are dropped. *damage,
// if given, receives what the reader skipped. after_event, if given, is
// called after each event with the log offset read so far (bytes); its
// false stops the replay there (an export whose output failed).
void ReplayLogInto(log::KlogReader reader, Pipeline* p, log::KlogDamage* damage = nullptr,
                   const std::function<bool(uint64_t log_offset)>& after_event = {});

}  // namespace khep::app

#endif  // KHEP_HOST_APP_REPLAY_HPP_
