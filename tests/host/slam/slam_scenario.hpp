// An integer-only SLAM scenario for tests: a 0.6 x 0.4 m arena at 10 mm with
// a box inside and a bump on one wall, a truth path that follows its walls
// round once and a bit (so
// the end revisits the start: a loop closure), odometry whose turns are 3 %
// too large and whose steps are 2 % too short, and readings from the exact
// grid ray cast of each Khepera sensor through the rnr-sdk response curve.
// Portable: test_slam_hash runs it under qemu-m68k too.
#pragma once

#include <khep/fixed.h>

#include <cstdint>
#include <vector>

#include "../localisation/exact_scan.hpp"
#include "khep/localisation/beam_map.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/slam/rbpf_slam.hpp"

namespace khep::slam::testing {

namespace loc = khep::localisation;

inline mapping::CellMap Arena() {
  return loc::testing::BoxArena(60, 40, 10000,
                                {{0, 0, 59, 1},
                                 {0, 38, 59, 39},
                                 {0, 0, 1, 39},
                                 {58, 0, 59, 39},
                                 {20, 14, 27, 19},  // inside, out of the path's sight
                                 {30, 2, 33, 3}});  // a bump on the bottom wall: a feature along it
}

struct Step {
  int32_t forward_um;
  int32_t turn;  // angle32, signed
};

// From (60, 60) mm facing +x, round the arena anticlockwise 40 mm from the
// walls (the right-hand sensors see them), in 5 mm / 5 deg steps, then
// 200 mm along the first side again.
inline std::vector<Step> LoopPath() {
  const int32_t deg5 = static_cast<int32_t>(loc::Angle32FromMdeg(5000));
  std::vector<Step> s;
  auto run = [&s](int n, int32_t fwd, int32_t turn) {
    for (int i = 0; i < n; i++) s.push_back({fwd, turn});
  };
  for (int side = 0; side < 4; side++) {
    run(side % 2 ? 56 : 96, 5000, 0);
    run(18, 0, deg5);  // left 90 deg in the corner
  }
  run(40, 5000, 0);
  return s;
}

inline void Advance(loc::Pose* p, int32_t forward_um, int32_t turn) {
  p->theta += static_cast<uint32_t>(turn / 2);
  p->x_um += static_cast<int32_t>((static_cast<int64_t>(forward_um) * angle32_cos(p->theta)) >> 30);
  p->y_um += static_cast<int32_t>((static_cast<int64_t>(forward_um) * angle32_sin(p->theta)) >> 30);
  p->theta += static_cast<uint32_t>(turn - turn / 2);
}

struct ScenarioResult {
  uint64_t hash = 0;
  int updates = 0;
  int64_t slam_err_um = 0;  // |best - truth| at the end
  int64_t odom_err_um = 0;  // |odometry - truth| at the end (same frame)
  uint64_t resamples = 0;
  size_t tile_bytes = 0;
  size_t tiles_all = 0;  // tiles over all particles, shared counted each time
};

inline int64_t Dist(const loc::Pose& a, const loc::Pose& b) {
  const int64_t dx = static_cast<int64_t>(a.x_um) - b.x_um,
                dy = static_cast<int64_t>(a.y_um) - b.y_um;
  return static_cast<int64_t>(khep_isqrt64(static_cast<uint64_t>(dx * dx + dy * dy)));
}

inline ScenarioResult RunLoop(const SlamParams& params) {
  const mapping::CellMap map = Arena();
  loc::BeamMapParams bp;
  bp.dir_bits = 6;
  const loc::BeamMap bm(map, bp);
  const mapping::IrResponse curve;
  RbpfSlam slam(params, curve);
  loc::Pose truth{60000, 60000, 0};
  loc::Pose odom = truth;
  slam.Start(truth);
  {
    uint16_t raw0[8];  // the reference scan: Start's pose is this odometry's
    loc::testing::ExactScan(bm, params.beam.sensors, curve, truth, 80, raw0);
    slam.Update(odom, raw0, 8, 0);
  }
  ScenarioResult r;
  for (const Step& st : LoopPath()) {
    Advance(&truth, st.forward_um, st.turn);
    Advance(&odom, st.forward_um - st.forward_um / 50, st.turn + st.turn / 33);
    uint16_t raw[8];
    loc::testing::ExactScan(bm, params.beam.sensors, curve, truth, 80, raw);
    if (slam.Update(odom, raw, 8, 0)) r.updates++;
  }
  r.hash = slam.Hash();
  r.slam_err_um = Dist(slam.estimate().best, truth);
  r.odom_err_um = Dist(odom, truth);
  r.resamples = slam.resamples();
  r.tile_bytes = slam.distinct_tile_bytes();
  for (size_t i = 0; i < slam.particles().size(); i++) r.tiles_all += slam.map(i).tile_count();
  return r;
}

}  // namespace khep::slam::testing
