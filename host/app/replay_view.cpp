#include "khep/app/replay_view.hpp"

#include <time.h>

#include <algorithm>
#include <cstdint>
#include <iostream>
#include <optional>

#include "khep/app/commands.hpp"
#include "khep/app/run_loop.hpp"
#include "khep/io/serial_port.hpp"

namespace khep::app {
namespace {

// Events fed per turn at most, so the controls are read even while a seek
// or a high speed replays a long stretch.
constexpr int kMaxStepsPerTurn = 20000;
constexpr double kMinSpeed = 0.05;
constexpr double kMaxSpeed = 200;

void SleepMs(int ms) {
  struct timespec ts = {0, ms * 1000000L};
  nanosleep(&ts, nullptr);
}

}  // namespace

int RunReplayView(const ReplayViewSetup& setup, view::ViewServer* server,
                  ViewPublisher* publisher) {
  std::unique_ptr<Pipeline> p;
  std::unique_ptr<LogReplayer> r;
  if (!setup.start(&p, &r)) return kExitFailure;
  bool at_end = false;
  bool playing = true;
  double speed = std::clamp(setup.speed, kMinSpeed, kMaxSpeed);
  double end_s = setup.end_s;
  // Mission time runs from (anchor_host_us, anchor_mission_ms) at speed.
  uint64_t anchor_host_us = io::MonotonicUs();
  uint64_t anchor_mission_ms = 0;
  auto anchor = [&] {
    anchor_host_us = io::MonotonicUs();
    anchor_mission_ms = p->mission_t_ms();
  };
  auto restart = [&]() -> bool {
    p.reset();
    r.reset();
    if (!setup.start(&p, &r)) return false;
    at_end = false;
    publisher->Reset();
    return true;
  };
  // Feeds events until mission time reaches target_ms or the log ends.
  auto run_to = [&](uint64_t target_ms) {
    for (int i = 0; i < kMaxStepsPerTurn && !at_end && p->mission_t_ms() < target_ms; i++) {
      if (!r->Step()) {
        at_end = true;
        end_s = std::max(end_s, p->mission_t_ms() / 1000.0);
      }
    }
  };
  while (!StopSignalReceived()) {
    bool force = false;
    while (std::optional<view::ControlRequest> c = server->TakeControl()) {
      force = true;
      if (c->action == "play") {
        if (at_end && !restart()) return kExitFailure;
        playing = true;
      } else if (c->action == "pause") {
        playing = false;
      } else if (c->action == "speed") {
        speed = std::clamp(c->value, kMinSpeed, kMaxSpeed);
      } else if (c->action == "seek") {
        const uint64_t target_ms = static_cast<uint64_t>(std::max(0.0, c->value) * 1000.0);
        if (target_ms < p->mission_t_ms() && !restart()) return kExitFailure;
        // A seek finishes in this turn, however long the stretch.
        while (!at_end && p->mission_t_ms() < target_ms) run_to(target_ms);
      }
      anchor();
    }
    if (playing && !at_end) {
      const double elapsed_ms = (io::MonotonicUs() - anchor_host_us) / 1000.0 * speed;
      run_to(anchor_mission_ms + static_cast<uint64_t>(elapsed_ms));
      if (at_end) playing = false, force = true;
    }
    if (force || publisher->Due()) {
      ViewExtras x;
      x.paused = p->paused();
      x.keys = p->key_presses();
      x.link = r->stats();
      x.link_up = p->session_up();
      x.telemetry_hz = p->telemetry_rate_hz();
      if (const task::Mission* m = p->mission()) x.rounds = m->counters().rounds;
      ViewExtras::Replay rp;
      rp.end_s = std::max(end_s, p->mission_t_ms() / 1000.0);
      rp.speed = speed;
      rp.playing = playing;
      x.replay = rp;
      publisher->Offer(*p, std::move(x), force);
    }
    SleepMs(playing ? 5 : 20);
  }
  std::cout << "khepd: view stopped\n" << std::flush;
  return kExitOk;
}

}  // namespace khep::app
