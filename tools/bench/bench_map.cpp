// khep-bench map: W-MAP of ../shared/bench/WORKLOADS.md.
//
// An 800 x 800 grid at 0.04 m with an 8 x 8 m room at its centre. Scan k:
// robot at room centre + 1 m (cos k deg, sin k deg), heading 90 + k deg, 360
// beams at 1 deg, each with the exact distance to the room's walls; every
// beam is traced from the robot's cell to its end cell with a free update
// along it and an occupied update at the end (OccupancyGrid::IntegrateRay).
// 500 scans per run, on a fresh grid each run; the beam end points are
// computed before the clock starts, so only ray integration is timed.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "bench.hpp"
#include "khep/mapping/occupancy_grid.hpp"
#include "khep/pose.hpp"

namespace {

using khep::kPi;
using khep::bench::NowUs;
using khep::bench::Summarise;
using khep::mapping::CellIndex;
using khep::mapping::OccupancyGrid;

// Distance from (x, y) inside the axis-aligned square [lo, hi]^2 to its
// boundary along heading a.
double ToWalls(double x, double y, double a, double lo, double hi) {
  const double c = std::cos(a), s = std::sin(a);
  double t = 1e300;
  if (c > 1e-12) t = std::fmin(t, (hi - x) / c);
  if (c < -1e-12) t = std::fmin(t, (lo - x) / c);
  if (s > 1e-12) t = std::fmin(t, (hi - y) / s);
  if (s < -1e-12) t = std::fmin(t, (lo - y) / s);
  return t;
}

int RunMap(int argc, char** argv) {
  int runs = 11;
  for (int i = 0; i < argc; i++) {
    if (!std::strcmp(argv[i], "--runs") && i + 1 < argc) {
      runs = std::max(1, std::atoi(argv[++i]));
    } else {
      std::fprintf(stderr, "usage: khep-bench map [--runs R]\n");
      return 2;
    }
  }
  constexpr int kScans = 500, kBeams = 360;
  constexpr int32_t kResUm = 40000;
  constexpr double kCentre = 16.0, kHalf = 4.0;
  std::vector<CellIndex> from, to;
  from.reserve(kScans * kBeams);
  to.reserve(kScans * kBeams);
  const OccupancyGrid shape(kResUm);
  for (int k = 0; k < kScans; k++) {
    const double ka = k * kPi / 180;
    const double x = kCentre + std::cos(ka), y = kCentre + std::sin(ka);
    const double heading = (90 + k) * kPi / 180;
    const CellIndex start = shape.CellAt(static_cast<int32_t>(std::lround(x * 1e6)),
                                         static_cast<int32_t>(std::lround(y * 1e6)));
    for (int b = 0; b < kBeams; b++) {
      const double a = heading + b * kPi / 180;
      const double t = ToWalls(x, y, a, kCentre - kHalf, kCentre + kHalf);
      const double ex = x + t * std::cos(a), ey = y + t * std::sin(a);
      from.push_back(start);
      to.push_back(shape.CellAt(static_cast<int32_t>(std::lround(ex * 1e6)),
                                static_cast<int32_t>(std::lround(ey * 1e6))));
    }
  }
  std::vector<double> rays_s, cells_s, ms;
  long long cells_per_run = 0;
  size_t tiles = 0;
  for (int r = 0; r < runs; r++) {
    OccupancyGrid g(kResUm);
    long long cells = 0;
    const double t0 = NowUs();
    for (size_t i = 0; i < from.size(); i++) cells += g.IntegrateRay(from[i], to[i], true);
    const double dt = NowUs() - t0;
    cells_per_run = cells;
    tiles = g.tile_count();
    ms.push_back(dt / 1000);
    rays_s.push_back(from.size() / (dt * 1e-6));
    cells_s.push_back(cells / (dt * 1e-6));
  }
  const auto r = Summarise(rays_s), c = Summarise(cells_s), t = Summarise(ms);
  std::printf("workload W-MAP (../shared/bench/WORKLOADS.md)\n");
  std::printf(
      "  grid: 800 x 800 cells at 0.04 m (sparse, 64 x 64 tiles: %zu allocated), 8 x 8 m room\n",
      tiles);
  std::printf(
      "  scans: %d x %d beams, robot 1 m from the room centre; %zu rays, %lld cell updates "
      "per run (%.1f per ray)\n",
      kScans, kBeams, from.size(), cells_per_run, static_cast<double>(cells_per_run) / from.size());
  std::printf("  runs: %zu (fresh grid each)\n", r.runs);
  std::printf("    rays/s    median %8.2f M   min %8.2f M   max %8.2f M\n", r.median / 1e6,
              r.min / 1e6, r.max / 1e6);
  std::printf("    cells/s   median %8.1f M   min %8.1f M   max %8.1f M\n", c.median / 1e6,
              c.min / 1e6, c.max / 1e6);
  std::printf("    per run   median %8.2f ms  min %8.2f ms  max %8.2f ms\n", t.median, t.min,
              t.max);
  return 0;
}

}  // namespace

KHEP_BENCH("map", "W-MAP: ray integration into the occupancy grid (rays/s, cells/s)", RunMap);
