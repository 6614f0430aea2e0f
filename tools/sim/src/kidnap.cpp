#include "khep/sim/kidnap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <vector>

namespace khep::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

}  // namespace

std::optional<Pose2> RandomKidnapPlace(const world::Grid& grid, double body_radius_m,
                                       const Pose2& from, Rng* rng) {
  const int w = grid.width();
  const int h = grid.height();
  if (w <= 0 || h <= 0) return std::nullopt;
  // Cell centres in the map frame: the grid's own transform, inverted from
  // ToGrid at two points (the map may be rotated).
  double gx0, gy0, gx1, gy1, gx2, gy2;
  grid.ToGrid(0, 0, &gx0, &gy0);
  grid.ToGrid(1, 0, &gx1, &gy1);
  grid.ToGrid(0, 1, &gx2, &gy2);
  // [gx gy]^T = g0 + A [x y]^T with A's columns (g1 - g0) and (g2 - g0).
  const double a = gx1 - gx0, b = gx2 - gx0, c = gy1 - gy0, d = gy2 - gy0;
  const double det = a * d - b * c;
  if (det == 0) return std::nullopt;
  const auto centre = [&](int ix, int iy) {
    const double u = ix + 0.5 - gx0, v = iy + 0.5 - gy0;
    return Pose2{(d * u - b * v) / det, (a * v - c * u) / det, 0};
  };
  const double radius = body_radius_m + kKidnapClearanceM;
  std::vector<uint8_t> state(static_cast<size_t>(w) * h, 0);  // 1 queued, 2 fits
  const auto fits = [&](int ix, int iy) {
    const Pose2 p = centre(ix, iy);
    return !grid.BlockedCell(ix, iy) && grid.DiscContact(p.x_m, p.y_m, radius).penetration_m <= 0;
  };
  double fx, fy;
  grid.ToGrid(from.x_m, from.y_m, &fx, &fy);
  const int sx = static_cast<int>(std::floor(fx)), sy = static_cast<int>(std::floor(fy));
  if (sx < 0 || sy < 0 || sx >= w || sy >= h) return std::nullopt;
  // The robot may stand closer to a wall than the clearance: start the fill
  // from the nearest fitting cell within a few cells of it.
  std::deque<int> queue;
  for (int r = 0; r <= 5 && queue.empty(); ++r) {
    for (int iy = sy - r; iy <= sy + r; ++iy) {
      for (int ix = sx - r; ix <= sx + r; ++ix) {
        if (ix < 0 || iy < 0 || ix >= w || iy >= h) continue;
        if (std::max(std::abs(ix - sx), std::abs(iy - sy)) != r) continue;
        if (state[iy * w + ix] == 0 && fits(ix, iy)) {
          state[iy * w + ix] = 1;
          queue.push_back(iy * w + ix);
        }
      }
    }
  }
  std::vector<int> reach;
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    reach.push_back(i);
    const int ix = i % w, iy = i / w;
    const int nx[4] = {ix + 1, ix - 1, ix, ix};
    const int ny[4] = {iy, iy, iy + 1, iy - 1};
    for (int k = 0; k < 4; ++k) {
      if (nx[k] < 0 || ny[k] < 0 || nx[k] >= w || ny[k] >= h) continue;
      const int j = ny[k] * w + nx[k];
      if (state[j] != 0) continue;
      state[j] = 1;
      if (fits(nx[k], ny[k])) queue.push_back(j);
    }
  }
  if (reach.empty()) return std::nullopt;
  const auto distance = [&](int i) {
    const Pose2 p = centre(i % w, i / w);
    return std::hypot(p.x_m - from.x_m, p.y_m - from.y_m);
  };
  std::vector<int> far;
  for (int i : reach) {
    if (distance(i) >= kKidnapMinDistanceM) far.push_back(i);
  }
  if (far.empty()) {
    // A small arena: the farthest quarter of what is reachable.
    std::vector<int> sorted = reach;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [&](int p, int q) { return distance(p) > distance(q); });
    sorted.resize(std::max<size_t>(1, sorted.size() / 4));
    far = sorted;
  }
  const size_t pick = std::min(
      far.size() - 1, static_cast<size_t>(rng->Uniform() * static_cast<double>(far.size())));
  Pose2 to = centre(far[pick] % w, far[pick] / w);
  to.theta_rad = rng->Uniform(-kPi, kPi);
  return to;
}

}  // namespace khep::sim
