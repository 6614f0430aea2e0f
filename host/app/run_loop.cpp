#include "khep/app/run_loop.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>
#include <utility>
#include <variant>
#include <vector>

#include "khep/app/commands.hpp"
#include "khep/app/key_input.hpp"
#include "khep/app/map_file.hpp"
#include "khep/app/rtt_window.hpp"
#include "khep/app/tick_meter.hpp"
#include "khep/io/serial_port.hpp"
#include "khep/log/input_record.hpp"
#include "khep/pose.hpp"

namespace khep::app {
namespace {

volatile sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int sig) { g_stop_signal = sig; }

std::string Fixed(double v, const char* fmt) {
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

std::string StatusText(const Pipeline& p, const link::LinkStats& s, bool up) {
  std::ostringstream o;
  char b[96];
  std::snprintf(b, sizeof(b), "%.2f", p.mission_t_ms() / 1000.0);
  o << "t " << b << " s";
  const NavEstimate& e = p.estimate();
  std::snprintf(b, sizeof(b), "  pose %.1f,%.1f mm %.1f deg", e.x_m * 1e3, e.y_m * 1e3,
                e.theta_rad * 180.0 / kPi);
  o << b;
  if (e.from_filter) {
    std::snprintf(b, sizeof(b), "  sd %.1f mm %.1f deg  n %u %s", e.sd_xy_m * 1e3,
                  e.sd_theta_rad * 180.0 / kPi, e.particles, e.confident ? "ok" : "LOW");
    o << b;
  } else {
    o << "  (odometry)";
  }
  if (const task::Mission* m = p.mission()) {
    o << "  " << task::ToString(m->state()) << " round " << m->counters().rounds << " food "
      << m->counters().food_delivered;
  }
  if (const control::Explorer* x = p.explorer(); x && !p.mission()) {
    o << "  explore " << control::ToString(x->phase());
    if (p.mapping_first()) o << " (mapping, then the mission)";
  }
  std::snprintf(b, sizeof(b), "%.1f", p.telemetry_rate_hz());
  o << "  " << b << " Hz  errors " << s.errors() << "  "
    << (up ? std::string("link ") + link::ProtocolName(p.protocol()) : std::string("link DOWN"));
  if (s.disconnects) o << " (reconnects " << s.disconnects << ")";
  return o.str();
}

// The view's controls since the last turn, then a frame if one is due.
// True when the view asked to stop (the run then ends as on a signal).
template <typename KeyFn>
bool ViewControls(const RunLoopOptions& o, KeyFn& operator_key, link::SerialLink* link,
                  Pipeline* pipeline) {
  while (std::optional<view::ControlRequest> c = o.view->TakeControl()) {
    if (c->action == "stop") {
      link->Note("stop requested from the view");
      std::cout << "\nkhepd: stop requested from the view at mission time "
                << Fixed(pipeline->mission_t_ms() / 1000.0, "%.2f") << " s: stopping the wheels\n"
                << std::flush;
      return true;
    }
    if (c->action == "food") operator_key(log::kFoodKey, "food key (view)");
    if (c->action == "pause") operator_key(log::kPauseKey, "paused (view)");
    if (c->action == "resume") operator_key(log::kResumeKey, "resumed (view)");
  }
  if (o.view_publisher && o.view_publisher->Due()) {
    ViewExtras x;
    x.paused = pipeline->paused();
    x.keys = pipeline->key_presses();
    x.link = link->stats();
    x.link_up = link->session_up();
    x.telemetry_hz = pipeline->telemetry_rate_hz();
    if (const task::Mission* m = pipeline->mission()) x.rounds = m->counters().rounds;
    o.view_publisher->Offer(*pipeline, std::move(x));
  }
  return false;
}

}  // namespace

bool StopSignalReceived() { return g_stop_signal != 0; }

void InstallStopSignals() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: poll() must return so the loop sees it
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // A closed terminal (ssh gone) stops the run the same way, unless the
  // user asked for it to be ignored (nohup).
  struct sigaction hup;
  if (sigaction(SIGHUP, nullptr, &hup) == 0 && hup.sa_handler != SIG_IGN) {
    sigaction(SIGHUP, &sa, nullptr);
  }
  signal(SIGPIPE, SIG_IGN);
  signal(SIGXFSZ, SIG_IGN);
}

RunLoopResult RunEventLoop(const RunLoopOptions& o, const Config& config, Pipeline* pipeline,
                           link::SerialLink* link, log::KlogWriter* writer, uint64_t epoch_us,
                           SimProcess* sim) {
  const bool tty = o.status_line;
  RunLoopResult result;
  result.exit_code = kExitOk;
  std::vector<link::Message> commands;
  uint64_t next_plain_ms = 0;
  uint64_t last_line_us = 0;
  bool warned_silent = false;
  // Command latency, measured only (tick_meter.hpp): a command written
  // since the last look answers the open tick.
  TickMeter ticks;
  uint64_t writes_seen = 0;
  auto note_writes = [&] {
    if (link->command_writes() == writes_seen) return;
    writes_seen = link->command_writes();
    ticks.OnCommandWritten(link->last_command_write_us());
  };
  // One event from the link: through the pipeline, its commands out.
  size_t health_printed = 0;   // IR health events already printed
  size_t explore_printed = 0;  // and exploration events
  // A failed write of the log or of an output file, or empty.
  // --mode slam --task mission: the map frozen at the switch, written as
  // OUT/slam_map.yaml + .pgm at once (a failure ends the run as any failed
  // write does).
  bool slam_map_noted = false;
  std::string slam_map_failure;
  auto write_failure = [&]() -> std::string {
    if (writer->failed()) return writer->error();
    if (!slam_map_failure.empty()) return slam_map_failure;
    return o.output_failure ? o.output_failure() : std::string();
  };
  auto note_mapping_end = [&] {
    const MappingEnd* m = pipeline->mapping_end();
    if (!m || slam_map_noted) return;
    slam_map_noted = true;
    if (tty) std::cout << "\n";
    std::cout << "khepd: mapping ended at mission time " << Fixed(m->t_ms / 1000.0, "%.2f")
              << " s (" << m->reason << "): wheels stopped\n";
    if (!m->failure.empty()) {
      std::cout << "khepd: no mission: " << m->failure << "\n" << std::flush;
      return;
    }
    const std::string path = o.out_dir + "/slam_map.yaml";
    if (std::string e = WriteSlamMap(path, pipeline->slam_map()); !e.empty()) {
      slam_map_failure = e;
      return;
    }
    const mapping::MapImage& img = pipeline->slam_map();
    std::cout << "khepd: map frozen as " << path << " (" << img.width << " x " << img.height
              << " cells of " << Fixed(img.resolution_m * 1e3, "%.0f")
              << " mm); the mission runs on it, localised from the SLAM pose\n"
              << std::flush;
  };
  auto on_event = [&](const link::LinkEvent& e) {
    note_writes();
    if (const auto* up = std::get_if<link::SessionUp>(&e)) ticks.SetPeriodMs(up->info.period_ms);
    const auto* rx = std::get_if<link::Received>(&e);
    if (rx && pipeline->session_up() && std::holds_alternative<::khep_telemetry>(rx->message)) {
      ticks.OnTick(link->last_read_us());
    }
    commands.clear();
    pipeline->OnEvent(e, &commands);
    // Once a write has failed the run is over: nothing more drives the robot.
    if (write_failure().empty()) {
      for (const link::Message& m : commands) link->Send(m);
    }
    note_writes();
    note_mapping_end();
    const std::vector<IrHealthEvent>& he = pipeline->ir_health().events();
    for (; health_printed < he.size(); health_printed++) {
      if (tty) std::cout << "\n";
      std::cout << "khepd: " << IrHealthEventText(he[health_printed]) << "\n" << std::flush;
    }
    if (const control::Explorer* x = pipeline->explorer()) {
      for (; explore_printed < x->events().size(); explore_printed++) {
        if (tty) std::cout << "\n";
        std::cout << "khepd: explore " << x->events()[explore_printed] << "\n" << std::flush;
      }
    }
    if (!std::holds_alternative<link::Received>(e)) {
      if (tty) std::cout << "\n";
      std::cout << "khepd: " << link::ToString(e) << "\n" << std::flush;
    }
    const auto* up = std::get_if<link::SessionUp>(&e);
    if (up && up->protocol == link::Protocol::kBinary &&
        (up->info.wheel_base_um != config.wheel_base_um || up->info.pulse_nm != config.pulse_nm)) {
      std::cout << "khepd: note: the firmware integrates with wheel_base " << up->info.wheel_base_um
                << " um, pulse " << up->info.pulse_nm << " nm; host dead reckoning uses "
                << config.wheel_base_um << " um, " << config.pulse_nm << " nm (from "
                << config.robot_source << ")\n";
    }
  };
  // An operator key (the terminal's space bar, the view's buttons).
  auto operator_key = [&](uint8_t key, const char* what) {
    // Events already queued were logged before the press: the pipeline
    // takes them first, so its order is the log's (Poll(0) reads
    // nothing new) and a replay gives the press at the same place.
    while (std::optional<link::LinkEvent> q = link->Poll(0)) on_event(*q);
    writer->OnRecord(log::MakeKeyRecord(key, io::MonotonicUs() - epoch_us));
    pipeline->OnOperatorKey(key);
    if (tty) std::cout << "\n";
    std::cout << "khepd: " << what << " at mission time "
              << Fixed(pipeline->mission_t_ms() / 1000.0, "%.2f") << " s\n"
              << std::flush;
  };
  // The space bar on khepd's terminal: "food here" (stdin a tty only).
  TerminalKeys keys;
  if (keys.Start(STDIN_FILENO)) {
    std::cout << "khepd: press space for \"food here\"\n" << std::flush;
  }
  RttWindow rtt;
  for (;;) {
    if (g_stop_signal) {
      link->Note(std::string("stop requested by signal ") + std::to_string(g_stop_signal));
      break;
    }
    std::optional<link::LinkEvent> ev = link->Poll(50);
    if (link->AtEnd()) {
      std::cerr << "\nkhepd: " << link->error() << "\n";
      result.exit_code = kExitFailure;
      break;
    }
    if (ev) on_event(*ev);
    note_writes();  // a stock command that waited for a reply slot
    rtt.Observe(link->stats().rtt);
    for (char key : keys.Read()) {
      if (static_cast<uint8_t>(key) != log::kFoodKey) continue;
      operator_key(log::kFoodKey, "food key (space)");
    }
    if (o.view && ViewControls(o, operator_key, link, pipeline)) break;
    if (std::string f = write_failure(); !f.empty()) {
      link->Note("write failed: " + f);
      result.failure = f;
      result.exit_code = kExitFailure;
      break;
    }
    uint64_t host_ms = (io::MonotonicUs() - epoch_us) / 1000u;
    if (!warned_silent && !pipeline->session_up() && link->stats().sessions == 0 &&
        host_ms > 3000) {
      std::cerr << "khepd: no answer on " << o.port
                << " yet (is the robot on, in a serial mode, at " << config.baud << " baud?)\n";
      warned_silent = true;
    }
    if (tty && io::MonotonicUs() - last_line_us > 250000) {
      last_line_us = io::MonotonicUs();
      std::cout << "\r\033[K" << StatusText(*pipeline, link->stats(), link->session_up())
                << std::flush;
    }
    if (o.status_plain && pipeline->mission_t_ms() >= next_plain_ms && pipeline->telemetry() > 0) {
      std::cout << StatusText(*pipeline, link->stats(), link->session_up()) << "\n" << std::flush;
      next_plain_ms =
          pipeline->mission_t_ms() + static_cast<uint64_t>(config.status_every_s) * 1000u;
    }
    if (pipeline->finished()) {
      link->Note(pipeline->finished_note());
      break;
    }
    if (o.duration_ms && pipeline->mission_t_ms() >= o.duration_ms) {
      link->Note("duration reached");
      break;
    }
    if (o.wall_limit_ms && host_ms >= o.wall_limit_ms) {
      link->Note("wall-clock limit reached");
      std::cerr << "\nkhepd: --wall-limit reached before the run ended\n";
      result.exit_code = kExitFailure;
      break;
    }
    if (sim && !sim->Running()) {
      std::cerr << "\nkhepd: khep-sim ended (" << sim->how_it_ended() << "); see " << o.out_dir
                << "/khep-sim.log\n";
      link->Note("khep-sim ended: " + sim->how_it_ended());
      result.exit_code = kExitFailure;
      break;
    }
  }
  keys.Stop();
  if (tty) std::cout << "\n";
  result.rtt_median_us = rtt.median_us();
  ticks.Finish();
  result.ticks = ticks.figures();

  // Events already queued were logged: the pipeline takes them too, so a
  // replay (which stops at the kBegin mark) sees exactly what it saw.
  while (std::optional<link::LinkEvent> ev = link->Poll(0)) {
    commands.clear();
    pipeline->OnEvent(*ev, &commands);
  }
  link->MarkShutdown();
  const bool was_up = link->session_up();
  result.wheels_stopped = link->StopWheels(1500);
  if (was_up && !result.wheels_stopped) {
    std::cerr << "khepd: WARNING: the wheel stop was not confirmed by the robot\n";
    if (result.exit_code == kExitOk) result.exit_code = kExitFailure;
  } else if (result.wheels_stopped) {
    const bool stock = link->protocol() == link::Protocol::kStock;
    std::cout << "khepd: wheels stopped (" << (stock ? "D,0,0 answered" : "STOP acknowledged")
              << ")\n"
              << std::flush;
  }
  if (!result.failure.empty()) {
    std::cerr << "khepd: run stopped: " << result.failure;
    if (writer->failed()) {
      std::cerr << "; the log is whole up to there, " << writer->dropped_records()
                << " later records not logged";
    }
    std::cerr << "\n";
  }
  return result;
}

}  // namespace khep::app
