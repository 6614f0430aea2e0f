// The view's frames (host/view): a scene and the maps as the JSON the page
// (host/view/page/view.js) draws. Map frame, metres and radians, as the
// scene (scene.hpp); particles in mm and mrad to keep frames small.
//
// Scene frame, one object:
//   t_s, telemetry, mode, task, state, paused, keys (food key presses),
//   rounds, food_found, food_collected, food_delivered,
//   est {x, y, th, cov [xx, xy, yy] (m^2), sd_xy, sd_th, confident, filter},
//   particles [x_mm, y_mm, th_mrad, ...] (at most ViewFrameOptions), particles_total,
//   path [[x, y], ...], corners [[x, y], ...],
//   frontiers [{x, y, length, cells [x, y, ...]}],
//   food [{id, x, y, carried, pickups}], drops [{x, y, err (m), t_s}],
//   nest {x, y, r}, start {x, y, th},
//   beams [{x0, y0, x1, y1, raw, hit, ignored}],
//   truth {x, y, th, t_s} or null, link {...} or null, cpu_pct,
//   replay {end_s, speed, playing} (khepd view only).
// Map frame: {known: GRID or null, built: GRID or null, version}, where
// GRID is {w, h, res, ox, oy, cells: base64 of w*h bytes, row 0 at the
// bottom, 0..100 occupancy percent, 255 unknown}.
#ifndef KHEP_HOST_APP_VIEW_FRAME_HPP_
#define KHEP_HOST_APP_VIEW_FRAME_HPP_

#include <cstdint>
#include <optional>
#include <string>

#include "khep/app/scene.hpp"
#include "khep/link/link.hpp"
#include "khep/mapping/map_io.hpp"

namespace khep::app {

// What the view shows besides the scene; filled by the loop that offers it.
struct ViewExtras {
  bool paused = false;
  uint64_t keys = 0;  // food key presses
  int rounds = 0;     // the mission's rounds
  // The link (live: the SerialLink's counters; replay: the recorded run's).
  std::optional<link::LinkStats> link;
  bool link_up = false;
  double telemetry_hz = 0;
  std::optional<double> cpu_percent;  // khepd's, % of one core
  struct Truth {
    Pose2 pose;
    double t_s = 0;  // the simulator's time of that pose
  };
  std::optional<Truth> truth;
  struct Replay {
    double end_s = 0;  // mission time at the log's end
    double speed = 1;
    bool playing = true;
  };
  std::optional<Replay> replay;
};

struct ViewFrameOptions {
  uint32_t max_particles = 1000;
};

std::string SceneJson(const Scene& s, const ViewExtras& x, const ViewFrameOptions& o = {});
// Either map may be null (drawn as absent).
std::string MapJson(const mapping::MapImage* known, const mapping::MapImage* built,
                    uint64_t version);

}  // namespace khep::app

#endif  // KHEP_HOST_APP_VIEW_FRAME_HPP_
