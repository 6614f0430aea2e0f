// `khepd replay`'s loop, shared with the map-only post-pass, log export and
// the tests: every event of a .klog through a pipeline, with the operator's
// key presses (log/input_record.hpp) given to it at their place among the
// events, as the run did.
#ifndef KHEP_HOST_APP_REPLAY_HPP_
#define KHEP_HOST_APP_REPLAY_HPP_

#include <cstdint>
#include <functional>

#include "khep/app/pipeline.hpp"
#include "khep/log/klog.hpp"

namespace khep::app {

// Feeds reader's records (from its current position) to *p until the log
// ends or its shutdown mark; the commands p returns are dropped. *damage,
// if given, receives what the reader skipped. after_event, if given, is
// called after each event with the log offset read so far (bytes); its
// false stops the replay there (an export whose output failed).
void ReplayLogInto(log::KlogReader reader, Pipeline* p, log::KlogDamage* damage = nullptr,
                   const std::function<bool(uint64_t log_offset)>& after_event = {});

}  // namespace khep::app

#endif  // KHEP_HOST_APP_REPLAY_HPP_
