// The event loop of `khepd run`: every event of the link through the
// pipeline and its commands out, the operator's food key, the status line,
// the stop conditions, and at the end the shutdown handshake (events
// already queued taken, the log's shutdown mark, the wheels stopped).
// Everything it does is logged by the link, so a replay of the .klog
// through the same pipeline makes the same decisions.
#ifndef KHEP_HOST_APP_RUN_LOOP_HPP_
#define KHEP_HOST_APP_RUN_LOOP_HPP_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "khep/app/khepd_config.hpp"
#include "khep/app/live_view.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/app/sim_process.hpp"
#include "khep/app/tick_meter.hpp"
#include "khep/link/serial_link.hpp"
#include "khep/log/klog.hpp"

namespace khep::app {

// SIGINT, SIGTERM and SIGHUP (unless ignored, as under nohup) end the loop (at its next turn, after
// the wheel stop of the handshake), without SA_RESTART so a blocked poll() returns; SIGPIPE is
// ignored, and so is SIGXFSZ: a file size limit fails the write (EFBIG), which stops the run,
// instead of killing khepd with the wheels turning.
void InstallStopSignals();
// True once one of those signals arrived (for loops other than RunEventLoop's).
bool StopSignalReceived();

struct RunLoopOptions {
  std::string port;            // named in the "no answer" hint
  bool status_line = false;    // a live status line (a terminal)
  bool status_plain = false;   // a status line every Config::status_every_s of mission time
  uint64_t duration_ms = 0;    // mission time to run; 0: until stopped
  uint64_t wall_limit_ms = 0;  // host time to give up after (exit 1); 0: none
  std::string out_dir;         // named when the simulator ends first
  // The first failed output file's message ("PATH: write failed: ..."),
  // empty while all are well; asked every turn. Not set: no such files.
  std::function<std::string()> output_failure;
  // The web view (--view), or null: its controls are taken every turn (the
  // food key, pause and resume logged and given as the terminal's key is;
  // stop ends the run as a signal does), and it gets a frame when one is
  // due. The publisher must be given with the server.
  view::ViewServer* view = nullptr;
  ViewPublisher* view_publisher = nullptr;
};

struct RunLoopResult {
  int exit_code = 0;                    // kExitOk, or kExitFailure (commands.hpp)
  bool wheels_stopped = false;          // the robot confirmed the final stop
  std::optional<double> rtt_median_us;  // of the RTTs the loop sampled (RttWindow)
  TickFigures ticks;                    // command latency, late and missed ticks
  std::string failure;                  // a failed write that ended the run, or empty
};

// Runs until a stop signal, the duration, the wall-clock limit, the end of
// the link, (sim, if not null) the simulator's exit or a failed write of
// the log or an output file, then does the shutdown handshake. After a
// failed write no other command is sent: the wheels are stopped, then the
// failure is printed (file and errno text) and the exit code is 1. The link is open and the writer
// is its tap; the pipeline's outputs are attached by the caller. Prints khepd's live lines (status,
// link events, IR health events, the food key) on stdout.
RunLoopResult RunEventLoop(const RunLoopOptions& o, const Config& config, Pipeline* pipeline,
                           link::SerialLink* link, log::KlogWriter* writer, uint64_t epoch_us,
                           SimProcess* sim);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_RUN_LOOP_HPP_
