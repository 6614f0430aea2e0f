#include "khep/app/replay.hpp"

#include <optional>
#include <utility>

#include "khep/log/input_record.hpp"

namespace khep::app {

LogReplayer::LogReplayer(log::KlogReader reader, Pipeline* p) : replay_(std::move(reader)), p_(p) {
  // The hook sees each record before the event it yields; a key record
  // yields none, so the key reaches the pipeline after every event logged
  // before it and before the next one: where the live loop gave it.
  replay_.set_record_hook([p](const link::Record& r) {
    if (std::optional<uint8_t> key = log::KeyOf(r)) p->OnOperatorKey(*key);
  });
}

bool LogReplayer::Step() {
  std::optional<link::LinkEvent> ev = replay_.Poll(0);
  if (!ev) return false;
  commands_.clear();
  p_->OnEvent(*ev, &commands_);
  for (const link::Message& m : commands_) replay_.Send(m);
  return true;
}

void ReplayLogInto(log::KlogReader reader, Pipeline* p, log::KlogDamage* damage,
                   const std::function<bool(uint64_t log_offset)>& after_event) {
  LogReplayer replayer(std::move(reader), p);
  while (replayer.Step()) {
    if (after_event && !after_event(replayer.offset())) break;
  }
  if (damage) *damage = replayer.damage();
}

}  // namespace khep::app
