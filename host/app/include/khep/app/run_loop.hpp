// The event loop of `khepd run`: every event of the link through the
// pipeline and its commands out, the operator's food key, the status line,
// the stop conditions, and at the end the shutdown handshake (events
// already queued taken, the log's shutdown mark, the wheels stopped).
// Everything it does is logged by the link, so a replay of the .klog
// through the same pipeline makes the same decisions.
#ifndef KHEP_HOST_APP_RUN_LOOP_HPP_
#define KHEP_HOST_APP_RUN_LOOP_HPP_

#include <cstdint>
#include <optional>
#include <string>

#include "khep/app/khepd_config.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/app/sim_process.hpp"
#include "khep/app/tick_meter.hpp"
#include "khep/link/serial_link.hpp"
#include "khep/log/klog.hpp"

namespace khep::app {

// SIGINT and SIGTERM end the loop (at its next turn, after the wheel stop
// of the handshake), without SA_RESTART so a blocked poll() returns;
// SIGPIPE is ignored.
void InstallStopSignals();

struct RunLoopOptions {
  std::string port;            // named in the "no answer" hint
  bool status_line = false;    // a live status line (a terminal)
  bool status_plain = false;   // a status line every Config::status_every_s of mission time
  uint64_t duration_ms = 0;    // mission time to run; 0: until stopped
  uint64_t wall_limit_ms = 0;  // host time to give up after (exit 1); 0: none
  std::string out_dir;         // named when the simulator ends first
};

struct RunLoopResult {
  int exit_code = 0;                    // kExitOk, or kExitFailure (commands.hpp)
  bool wheels_stopped = false;          // the robot confirmed the final stop
  std::optional<double> rtt_median_us;  // of the RTTs the loop sampled (RttWindow)
  TickFigures ticks;                    // command latency, late and missed ticks
};

// Runs until a stop signal, the duration, the wall-clock limit, the end of
// the link or (sim, if not null) the simulator's exit, then does the
// shutdown handshake. The link is open and the writer is its tap; the
// pipeline's outputs are attached by the caller. Prints khepd's live lines
// (status, link events, IR health events, the food key) on stdout.
RunLoopResult RunEventLoop(const RunLoopOptions& o, const Config& config, Pipeline* pipeline,
                           link::SerialLink* link, log::KlogWriter* writer, uint64_t epoch_us,
                           SimProcess* sim);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_RUN_LOOP_HPP_
