#include "khep/app/replay.hpp"

#include <utility>
#include <vector>

#include "khep/log/input_record.hpp"
#include "khep/log/replay_link.hpp"

namespace khep::app {

void ReplayLogInto(log::KlogReader reader, Pipeline* p, log::KlogDamage* damage,
                   const std::function<bool(uint64_t log_offset)>& after_event) {
  log::ReplayLink replay(std::move(reader));
  // The hook sees each record before the event it yields; a key record
  // yields none, so the press reaches the pipeline after every event logged
  // before it and before the next one: where the live loop gave it.
  replay.set_record_hook([p](const link::Record& r) {
    if (log::KeyOf(r) == log::kFoodKey) p->OnKeyPress();
  });
  std::vector<link::Message> commands;
  while (std::optional<link::LinkEvent> ev = replay.Poll(0)) {
    commands.clear();
    p->OnEvent(*ev, &commands);
    for (const link::Message& m : commands) replay.Send(m);
    if (after_event && !after_event(replay.reader().offset())) break;
  }
  if (damage) *damage = replay.reader().damage();
}

}  // namespace khep::app
