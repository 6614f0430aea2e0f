#include "khep/planning/smooth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace khep::planning {

bool LineOfSight(const CostGrid& grid, Cell a, Cell b, uint8_t max_cost) {
  const int dx = std::abs(b.x - a.x), dy = std::abs(b.y - a.y);
  const int sx = b.x > a.x ? 1 : -1, sy = b.y > a.y ? 1 : -1;
  int x = a.x, y = a.y;
  if (grid.at(x, y) > max_cost) return false;
  for (int ix = 0, iy = 0; ix < dx || iy < dy;) {
    const long tx = (1 + 2L * ix) * dy, ty = (1 + 2L * iy) * dx;
    if (tx == ty) {  // through a corner: both side cells are touched too
      if (grid.at(x + sx, y) > max_cost || grid.at(x, y + sy) > max_cost) {
        return false;
      }
      x += sx;
      y += sy;
      ++ix;
      ++iy;
    } else if (tx < ty) {
      x += sx;
      ++ix;
    } else {
      y += sy;
      ++iy;
    }
    if (grid.at(x, y) > max_cost) return false;
  }
  return true;
}

std::vector<Cell> SmoothPath(const CostGrid& grid, const std::vector<Cell>& path,
                             const SmoothOptions& options) {
  if (path.size() < 3) return path;
  std::vector<Cell> out{path.front()};
  size_t anchor = 0;
  const size_t n = path.size();
  while (anchor + 1 < n) {
    size_t best = anchor + 1;
    uint8_t worst = std::max(grid.at(path[anchor]), grid.at(path[best]));
    for (size_t k = anchor + 2; k < n; ++k) {
      worst = std::max(worst, grid.at(path[k]));
      const uint8_t limit = options.respect_cost ? std::min(worst, kMaxCost) : kMaxCost;
      if (!LineOfSight(grid, path[anchor], path[k], limit)) break;
      best = k;
    }
    out.push_back(path[best]);
    anchor = best;
  }
  return out;
}

std::vector<Point2> ToWorld(const CostGrid& grid, const std::vector<Cell>& path) {
  std::vector<Point2> out;
  out.reserve(path.size());
  for (Cell c : path) out.push_back(grid.CellToWorld(c));
  return out;
}

double PolylineLength_m(const std::vector<Point2>& points) {
  double len = 0;
  for (size_t i = 1; i < points.size(); ++i) {
    len += std::hypot(points[i].x_m - points[i - 1].x_m, points[i].y_m - points[i - 1].y_m);
  }
  return len;
}

}  // namespace khep::planning
