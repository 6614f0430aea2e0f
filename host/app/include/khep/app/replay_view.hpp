// `khepd view LOG`'s loop: the log replayed through a pipeline at a pace
// (mission time = host time x speed), its scenes offered to the view, the
// page's play, pause, speed and seek taken. Seeking forward replays on as
// fast as it can to the time asked; seeking back starts the replay again
// from the log's first record (a replay is exact, so the page shows what
// the run saw at that time; the cost is the replay up to there). Runs
// until a stop signal (InstallStopSignals).
#ifndef KHEP_HOST_APP_REPLAY_VIEW_HPP_
#define KHEP_HOST_APP_REPLAY_VIEW_HPP_

#include <functional>
#include <memory>

#include "khep/app/live_view.hpp"
#include "khep/app/pipeline.hpp"
#include "khep/app/replay.hpp"
#include "khep/view/view_server.hpp"

namespace khep::app {

struct ReplayViewSetup {
  // A new pipeline and its replayer at the log's first record (each
  // restart calls it); null on failure (it prints why).
  std::function<bool(std::unique_ptr<Pipeline>*, std::unique_ptr<LogReplayer>*)> start;
  double end_s = 0;  // the log's mission time span, as far as known beforehand
  double speed = 1;
};

// Returns the exit code (kExitOk after a stop signal, kExitFailure when the
// replay cannot start again).
int RunReplayView(const ReplayViewSetup& setup, view::ViewServer* server, ViewPublisher* publisher);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_REPLAY_VIEW_HPP_
