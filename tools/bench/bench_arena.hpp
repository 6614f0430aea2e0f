// The arena workloads' shared pieces (W-AMCL-IR of ../shared/bench/WORKLOADS.md
// and W-SLAM-IR of tools/bench/README.md): the map's default path, an exact
// ray cast against its occupied cells, and the counter-clockwise circle of
// 2 mm / 0.5 deg steps.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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

// The arena workloads' command line, `[--map PATH] [--n N]`, and the map
// loaded: 0 on success, else the exit code (2 usage, 1 a bad map), with
// the message on stderr naming the workload.
inline int ArenaSetup(const char* name, int argc, char** argv, std::vector<uint32_t>* ns,
                      map::MapImage* image, std::string* map_path) {
  *map_path = DefaultMapPath();
  for (int i = 0; i < argc; i++) {
    if (!std::strcmp(argv[i], "--map") && i + 1 < argc) {
      *map_path = argv[++i];
    } else if (!std::strcmp(argv[i], "--n") && i + 1 < argc) {
      *ns = {static_cast<uint32_t>(std::strtoul(argv[++i], nullptr, 10))};
    } else {
      std::fprintf(stderr, "usage: khep-bench %s [--map PATH] [--n N]\n", name);
      return 2;
    }
  }
  try {
    *image = map::LoadMapYaml(*map_path);
  } catch (const map::MapError& e) {
    std::fprintf(stderr, "khep-bench %s: %s\n", name, e.what());
    return 1;
  }
  return 0;
}

}  // namespace arena

}  // namespace khep::bench
