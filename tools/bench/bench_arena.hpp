// The arena workloads' shared pieces (W-AMCL-IR of ../shared/bench/WORKLOADS.md
// and W-SLAM-IR of tools/bench/README.md): the map's default path, an exact
// ray cast against its occupied cells, and the counter-clockwise circle of
// 2 mm / 0.5 deg steps.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "khep/mapping/map_io.hpp"
#include "khep/pose.hpp"

namespace khep::bench {

namespace arena {
namespace map = khep::mapping;
using khep::kPi;
constexpr double kDeg = khep::kDegToRad;

inline std::string DefaultMapPath() {
  // ../shared relative to the repository root; try the working directory's
  // view first, then the one next to this source file's checkout.
  const char* rel = "../shared/bench/amcl-ir-arena.yaml";
  if (FILE* f = std::fopen(rel, "r")) {
    std::fclose(f);
    return rel;
  }
  std::string src = __FILE__;  // <root>/tools/bench/bench_arena.hpp
  for (int i = 0; i < 3; i++) {
    const size_t s = src.find_last_of('/');
    if (s == std::string::npos) return rel;
    src.resize(s);
  }
  return src + "/" + rel;
}

// Exact ray cast against the map's occupied cells (value 100), metres.
// Returns < 0 when nothing is hit within max_m. Cell (i, j) spans
// [i r, (i + 1) r) from the map origin.
inline double CastM(const map::MapImage& m, double x, double y, double heading, double max_m) {
  const double r = m.resolution_m;
  const double px = (x - m.origin_x_m) / r, py = (y - m.origin_y_m) / r;
  const double dx = std::cos(heading), dy = std::sin(heading);
  long ix = static_cast<long>(std::floor(px)), iy = static_cast<long>(std::floor(py));
  if (m.at(static_cast<int>(ix), static_cast<int>(iy)) == map::kMapOccupied) return 0;
  const long sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  const double inf = 1e300;
  const double tdx = dx == 0 ? inf : 1.0 / std::fabs(dx), tdy = dy == 0 ? inf : 1.0 / std::fabs(dy);
  double tmx = dx == 0 ? inf : (dx > 0 ? (ix + 1 - px) : (px - ix)) * tdx;
  double tmy = dy == 0 ? inf : (dy > 0 ? (iy + 1 - py) : (py - iy)) * tdy;
  for (;;) {
    double t;
    if (tmx < tmy) {
      t = tmx;
      tmx += tdx;
      ix += sx;
    } else {
      t = tmy;
      tmy += tdy;
      iy += sy;
    }
    if (t * r > max_m) return -1;
    if (m.at(static_cast<int>(ix), static_cast<int>(iy)) == map::kMapOccupied) return t * r;
  }
}

struct TruthStep {
  double x, y, theta;
};

inline std::vector<TruthStep> TruthPath(int steps) {
  const double half = 0.25 * kDeg;
  const double radius = 0.002 / (2 * std::sin(half));
  std::vector<TruthStep> path;
  TruthStep s{0.5 + radius, 0.75, 90 * kDeg};
  path.push_back(s);
  for (int k = 0; k < steps; k++) {
    s.x += 0.002 * std::cos(s.theta + half);
    s.y += 0.002 * std::sin(s.theta + half);
    s.theta += 0.5 * kDeg;
    path.push_back(s);
  }
  return path;
}

}  // namespace arena

}  // namespace khep::bench
