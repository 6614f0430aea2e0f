// The web view of a pipeline (`khepd run --view`, `khepd view LOG`): the
// options behind --view and --view-token, and the publisher that turns the
// pipeline, after an event, into the server's frames (host/view).
//
// The publisher runs on the caller's loop and costs it a scene copy
// (MakeScene) at most rate_hz times a second of host time, and a scan of
// the built grid at most once a second when it changed; the JSON is written
// on the server's worker thread. It never blocks (ViewServer::Offer).
#ifndef KHEP_HOST_APP_LIVE_VIEW_HPP_
#define KHEP_HOST_APP_LIVE_VIEW_HPP_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "khep/app/pipeline.hpp"
#include "khep/app/sim_truth.hpp"
#include "khep/app/view_frame.hpp"
#include "khep/link/link.hpp"
#include "khep/mapping/map_io.hpp"
#include "khep/view/view_server.hpp"

namespace khep::app {

// The control actions of `khepd run --view` (food key, pause, resume, stop
// the wheels and end the run) and of `khepd view` (play, pause, seek to
// value s, speed value x).
extern const std::vector<std::string> kRunViewActions;
extern const std::vector<std::string> kReplayViewActions;

// --view [ADDR:]PORT and --view-token into server options. Throws
// ConfigError (exit 2) naming the option: a bad address, a non-loopback
// address without a token, a token shorter than 8 or with characters
// outside A-Z a-z 0-9 - _ . ~ (it travels in the page's URL).
view::ViewOptions ResolveViewOptions(const std::string& address, const std::string& token,
                                     const std::vector<std::string>& actions);

class ViewPublisher {
 public:
  // server must outlive the publisher; rate_hz: scene frames per second
  // of host time at most.
  explicit ViewPublisher(view::ViewServer* server, double rate_hz = 20);

  // Live runs: the simulator's ground truth file (sim/trajectory.tum), its
  // last line read as it grows (the simulator writes it in blocks, so the
  // true pose shown trails by up to a few hundred ms of simulated time).
  void set_truth_file(const std::string& path) { truth_file_ = path; }
  // Replays: the whole true track, read at the scene's mission time. Must
  // outlive the publisher.
  void set_truth_track(const TruthTrack* t) { truth_track_ = t; }

  // True when a scene frame is due (host time).
  bool Due() const;
  // Offers p's scene (and its maps when they changed) with x; force: even
  // when not due (a replay after a seek). Never blocks.
  void Offer(const Pipeline& p, ViewExtras x, bool force = false);
  // The pipeline was replaced (a replay started again): maps are sent anew.
  void Reset();

 private:
  struct Worker;
  view::ViewServer* server_;
  uint64_t period_us_;
  uint64_t last_scene_us_ = 0;
  uint64_t last_map_us_ = 0;
  bool map_sent_ = false;
  uint64_t map_version_ = 0;
  std::shared_ptr<const mapping::MapImage> known_;
  bool known_taken_ = false;
  std::string truth_file_;
  const TruthTrack* truth_track_ = nullptr;
  std::shared_ptr<Worker> worker_;  // state the render closures share (worker thread only)
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_LIVE_VIEW_HPP_
