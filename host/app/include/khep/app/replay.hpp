// `khepd replay`'s loop, shared with the map-only post-pass, log export and
// the tests: every event of a .klog through a pipeline, with the operator's
// key presses (log/input_record.hpp) given to it at their place among the
// events, as the run did.
#ifndef KHEP_HOST_APP_REPLAY_HPP_
#define KHEP_HOST_APP_REPLAY_HPP_

#include "khep/app/pipeline.hpp"
#include "khep/log/klog.hpp"

namespace khep::app {

// Feeds reader's records (from its current position) to *p until the log
// ends or its shutdown mark; the commands p returns are dropped. *damage,
// if given, receives what the reader skipped.
void ReplayLogInto(log::KlogReader reader, Pipeline* p, log::KlogDamage* damage = nullptr);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_REPLAY_HPP_
