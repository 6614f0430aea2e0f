#include "khep/world/grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace khep::world {
namespace {

// Coordinates are exact (as cells) within this many cells of the map; a
// point beyond it lies deep in the blocked outside.
constexpr double kFarCells = 1 << 29;

// floor(g) clamped to [lo, hi], and NaN taken as hi: an index that always
// converts to int, however far the point (a world file may give 1e300 m,
// or a map a resolution of 1e-300 m).
int FloorIn(double g, int lo, int hi) {
  const double f = std::floor(g);
  if (f < lo) return lo;
  if (!(f <= hi)) return hi;
  return static_cast<int>(f);
}

// The cell of grid coordinate g on an axis of size cells, or one just past
// the map's edge (-2 or size + 1) when g lies further out.
int CellOf(double g, int size) { return FloorIn(g, -2, size + 1); }

}  // namespace

Grid::Grid(const mapping::MapImage& map)
    : width_(map.width),
      height_(map.height),
      res_m_(map.resolution_m),
      ox_(map.origin_x_m),
      oy_(map.origin_y_m),
      cos_yaw_(std::cos(map.origin_yaw_rad)),
      sin_yaw_(std::sin(map.origin_yaw_rad)),
      blocked_(static_cast<size_t>(map.width) * map.height) {
  for (size_t i = 0; i < blocked_.size() && i < map.cells.size(); ++i) {
    const uint8_t v = map.cells[i];
    blocked_[i] = (v == mapping::kMapUnknown || v >= 50) ? 1 : 0;
  }
}

bool Grid::BlockedCell(int ix, int iy) const {
  if (ix < 0 || iy < 0 || ix >= width_ || iy >= height_) return true;
  return blocked_[static_cast<size_t>(iy) * width_ + ix] != 0;
}

void Grid::ToGrid(double x_m, double y_m, double* gx, double* gy) const {
  const double dx = x_m - ox_, dy = y_m - oy_;
  *gx = (cos_yaw_ * dx + sin_yaw_ * dy) / res_m_;
  *gy = (-sin_yaw_ * dx + cos_yaw_ * dy) / res_m_;
}

bool Grid::BlockedAt(double x_m, double y_m) const {
  double gx, gy;
  ToGrid(x_m, y_m, &gx, &gy);
  return BlockedCell(CellOf(gx, width_), CellOf(gy, height_));
}

double Grid::Cast(double x_m, double y_m, double angle_rad, double max_m) const {
  double gx, gy;
  ToGrid(x_m, y_m, &gx, &gy);
  // Direction in the grid frame.
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const double dx = cos_yaw_ * c + sin_yaw_ * s;
  const double dy = -sin_yaw_ * c + cos_yaw_ * s;
  int ix = CellOf(gx, width_);
  int iy = CellOf(gy, height_);
  if (BlockedCell(ix, iy)) return 0;
  const double max_cells = max_m / res_m_;
  const double inf = std::numeric_limits<double>::infinity();
  const int step_x = dx > 0 ? 1 : -1;
  const int step_y = dy > 0 ? 1 : -1;
  const double t_dx = dx != 0 ? std::fabs(1.0 / dx) : inf;
  const double t_dy = dy != 0 ? std::fabs(1.0 / dy) : inf;
  double t_mx = dx > 0 ? (ix + 1 - gx) * t_dx : dx < 0 ? (gx - ix) * t_dx : inf;
  double t_my = dy > 0 ? (iy + 1 - gy) * t_dy : dy < 0 ? (gy - iy) * t_dy : inf;
  for (;;) {
    double t;
    if (t_mx < t_my) {
      t = t_mx;
      ix += step_x;
      t_mx += t_dx;
    } else {
      t = t_my;
      iy += step_y;
      t_my += t_dy;
    }
    if (t >= max_cells) return max_m;
    if (BlockedCell(ix, iy)) return t * res_m_;
  }
}

Contact Grid::DiscContact(double x_m, double y_m, double r_m) const {
  double gx, gy;
  ToGrid(x_m, y_m, &gx, &gy);
  const double r = r_m / res_m_;
  Contact c;
  if (!(std::fabs(gx) < kFarCells && std::fabs(gy) < kFarCells)) {
    // Far outside (or NaN): inside a blocked cell, with no wall to name.
    c.penetration_m = (r + 0.5) * res_m_;
    return c;
  }
  const int cx = static_cast<int>(std::floor(gx)), cy = static_cast<int>(std::floor(gy));
  int x0, x1, y0, y1;
  if (BlockedCell(cx, cy)) {
    // The centre's own cell gives the deepest overlap (r + 0.5 cells), and
    // only the cells that touch the centre can tie with it.
    const int far = static_cast<int>(kFarCells) + 2;
    x0 = std::max(cx - 1, FloorIn(gx - r, -far, far));
    x1 = std::min(cx + 1, FloorIn(gx + r, -far, far));
    y0 = std::max(cy - 1, FloorIn(gy - r, -far, far));
    y1 = std::min(cy + 1, FloorIn(gy + r, -far, far));
  } else {
    // A free centre is on the map, and of the blocked cells outside it
    // those just past the edge are the nearest.
    x0 = CellOf(gx - r, width_);
    x1 = CellOf(gx + r, width_);
    y0 = CellOf(gy - r, height_);
    y1 = CellOf(gy + r, height_);
  }
  double best = 0, sx = 0, sy = 0;
  for (int iy = y0; iy <= y1; ++iy) {
    for (int ix = x0; ix <= x1; ++ix) {
      if (!BlockedCell(ix, iy)) continue;
      // Closest point of the cell square to the centre.
      const double px = std::clamp(gx, static_cast<double>(ix), ix + 1.0);
      const double py = std::clamp(gy, static_cast<double>(iy), iy + 1.0);
      double vx = gx - px, vy = gy - py;
      double d = std::hypot(vx, vy);
      double pen;
      if (d > 1e-12) {
        if (d >= r) continue;
        pen = r - d;
        vx /= d;
        vy /= d;
      } else {
        // Centre inside the cell: push out through the cell centre.
        vx = gx - (ix + 0.5);
        vy = gy - (iy + 0.5);
        const double n = std::hypot(vx, vy);
        if (n > 1e-12) {
          vx /= n;
          vy /= n;
        } else {
          vx = 1;
          vy = 0;
        }
        pen = r + 0.5;
      }
      // Push-out direction: that of the deepest cell (ties averaged), which
      // is the true wall normal for a flat wall and the corner direction at
      // a convex corner.
      if (pen > best + 1e-9) {
        best = pen;
        sx = vx;
        sy = vy;
      } else if (pen > best - 1e-9) {
        sx += vx;
        sy += vy;
      }
    }
  }
  if (best <= 0) return c;
  c.penetration_m = best * res_m_;
  const double n = std::hypot(sx, sy);
  if (n > 1e-12) {
    sx /= n;
    sy /= n;
  }
  // Back to the map frame.
  c.nx = cos_yaw_ * sx - sin_yaw_ * sy;
  c.ny = sin_yaw_ * sx + cos_yaw_ * sy;
  return c;
}

}  // namespace khep::world
