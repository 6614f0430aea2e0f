#include "khep/control/frontier.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

namespace khep::control {

CoverageGrid::CoverageGrid(int width, int height, double resolution_m, double origin_x_m,
                           double origin_y_m)
    : width_(std::max(width, 0)),
      height_(std::max(height, 0)),
      resolution_m_(resolution_m),
      origin_x_m_(origin_x_m),
      origin_y_m_(origin_y_m),
      seen_(static_cast<size_t>(width_) * height_, 0) {}

CoverageGrid CoverageGrid::Like(const planning::OccupancyView& map) {
  return CoverageGrid(map.width, map.height, map.resolution_m, map.origin_x_m, map.origin_y_m);
}

void CoverageGrid::MarkSeen(int ix, int iy) {
  if (!Contains(ix, iy)) return;
  uint8_t& c = seen_[static_cast<size_t>(iy) * width_ + ix];
  seen_count_ += c == 0;
  c = 1;
}

std::optional<planning::Cell> CoverageGrid::CellOf(Point2 p) const {
  if (resolution_m_ <= 0) return std::nullopt;
  const int ix = static_cast<int>(std::floor((p.x_m - origin_x_m_) / resolution_m_));
  const int iy = static_cast<int>(std::floor((p.y_m - origin_y_m_) / resolution_m_));
  if (!Contains(ix, iy)) return std::nullopt;
  return planning::Cell{ix, iy};
}

Point2 CoverageGrid::CentreOf(planning::Cell c) const {
  return {origin_x_m_ + (c.x + 0.5) * resolution_m_, origin_y_m_ + (c.y + 0.5) * resolution_m_};
}

void CoverageGrid::Clear() {
  std::fill(seen_.begin(), seen_.end(), 0);
  seen_count_ = 0;
}

namespace {

uint8_t MapAt(const planning::OccupancyView& map, int ix, int iy) {
  if (ix < 0 || iy < 0 || ix >= map.width || iy >= map.height) return 255;
  return map.cells[static_cast<size_t>(iy) * map.width + ix];
}

bool InMap(const planning::OccupancyView& map, int ix, int iy) {
  return ix >= 0 && iy >= 0 && ix < map.width && iy < map.height;
}

// No occupied cell strictly between (x0, y0) and (x1, y1) on their Bresenham line.
bool Visible(const planning::OccupancyView& map, const CellClasses& classes, int x0, int y0, int x1,
             int y1) {
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  int x = x0, y = y0;
  while (x != x1 || y != y1) {
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y += sy;
    }
    if ((x != x1 || y != y1) && classes.Occupied(MapAt(map, x, y))) return false;
  }
  return true;
}

bool Open(const planning::OccupancyView& map, const CoverageGrid* coverage,
          const CellClasses& classes, int ix, int iy) {
  if (!InMap(map, ix, iy)) return false;
  const uint8_t v = MapAt(map, ix, iy);
  if (classes.Occupied(v)) return false;
  if (!classes.Free(v)) return true;  // unknown
  return coverage != nullptr && !coverage->Seen(ix, iy);
}

}  // namespace

int CoverageGrid::MarkDisc(Point2 centre, double radius_m, const planning::OccupancyView* map,
                           const CellClasses& classes) {
  if (resolution_m_ <= 0) return 0;
  const double fx = (centre.x_m - origin_x_m_) / resolution_m_;
  const double fy = (centre.y_m - origin_y_m_) / resolution_m_;
  const int cx = static_cast<int>(std::floor(fx)), cy = static_cast<int>(std::floor(fy));
  const double r = radius_m / resolution_m_;
  const int ri = static_cast<int>(std::ceil(r));
  int marked = 0;
  for (int iy = cy - ri; iy <= cy + ri; ++iy) {
    for (int ix = cx - ri; ix <= cx + ri; ++ix) {
      if (!Contains(ix, iy) || Seen(ix, iy)) continue;
      const double ddx = ix + 0.5 - fx, ddy = iy + 0.5 - fy;
      if (ddx * ddx + ddy * ddy > r * r) continue;
      if (map != nullptr && !Visible(*map, classes, cx, cy, ix, iy)) continue;
      MarkSeen(ix, iy);
      ++marked;
    }
  }
  return marked;
}

void CoverageGrid::CopySeenFrom(const CoverageGrid& other) {
  for (int iy = 0; iy < other.height_; ++iy) {
    for (int ix = 0; ix < other.width_; ++ix) {
      if (!other.Seen(ix, iy)) continue;
      if (const auto c = CellOf(other.CentreOf({ix, iy}))) MarkSeen(c->x, c->y);
    }
  }
}

namespace {

int MaxCells(const FrontierParams& params, double res) {
  return std::max(params.min_cells, static_cast<int>(std::ceil(params.max_length_m / res)));
}

// Pieces of at most max_cells: repeatedly grow a breadth-first blob
// (8-connected, inside the cluster) from the first unassigned member, so
// each piece is one contiguous stretch even when the cluster is a ring.
std::vector<std::vector<planning::Cell>> Split(const std::vector<planning::Cell>& cluster,
                                               int max_cells) {
  std::vector<std::vector<planning::Cell>> pieces;
  if (static_cast<int>(cluster.size()) <= max_cells) {
    pieces.push_back(cluster);
    return pieces;
  }
  std::vector<uint8_t> taken(cluster.size(), 0);
  auto find = [&](planning::Cell c) -> int {
    for (size_t i = 0; i < cluster.size(); ++i) {
      if (cluster[i] == c) return static_cast<int>(i);
    }
    return -1;
  };
  for (size_t seed = 0; seed < cluster.size(); ++seed) {
    if (taken[seed]) continue;
    std::vector<planning::Cell> piece(1, cluster[seed]);
    taken[seed] = 1;
    for (size_t q = 0; q < piece.size() && static_cast<int>(piece.size()) < max_cells; ++q) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (static_cast<int>(piece.size()) >= max_cells) break;
          const int k = find({piece[q].x + dx, piece[q].y + dy});
          if (k < 0 || taken[k]) continue;
          taken[k] = 1;
          piece.push_back(cluster[k]);
        }
      }
    }
    pieces.push_back(std::move(piece));
  }
  return pieces;
}

// Centroid, middle member and outward normal of a set of frontier cells.
Frontier Describe(const planning::OccupancyView& map, const CoverageGrid* coverage,
                  const CellClasses& cls, std::vector<planning::Cell> cells) {
  static constexpr int k4[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const double res = map.resolution_m;
  Frontier f;
  f.cells = std::move(cells);
  double sx = 0, sy = 0, ox = 0, oy = 0;
  for (const planning::Cell& c : f.cells) {
    sx += c.x + 0.5;
    sy += c.y + 0.5;
    for (const auto& d : k4) {
      if (Open(map, coverage, cls, c.x + d[0], c.y + d[1])) {
        ox += d[0];
        oy += d[1];
      }
    }
  }
  const double n = static_cast<double>(f.cells.size());
  const double mx = sx / n, my = sy / n;
  f.centroid = {map.origin_x_m + mx * res, map.origin_y_m + my * res};
  double best = -1;
  for (const planning::Cell& c : f.cells) {
    const double d2 = (c.x + 0.5 - mx) * (c.x + 0.5 - mx) + (c.y + 0.5 - my) * (c.y + 0.5 - my);
    if (best < 0 || d2 < best) {
      best = d2;
      f.middle = c;
    }
  }
  const double on = std::hypot(ox, oy);
  if (on > 0) f.outward = {ox / on, oy / on};
  f.length_m = n * res;
  return f;
}

}  // namespace

std::vector<Frontier> FindFrontiers(const planning::OccupancyView& map,
                                    const CoverageGrid* coverage, const FrontierParams& params) {
  std::vector<Frontier> out;
  if (map.width <= 0 || map.height <= 0 || map.cells == nullptr) return out;
  if (coverage != nullptr && (coverage->width() != map.width || coverage->height() != map.height)) {
    coverage = nullptr;  // a mismatched coverage cannot be read cell for cell
  }
  const CellClasses& cls = params.classes;
  const int w = map.width, h = map.height;
  static constexpr int k4[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  // Mark first, cluster second: the marking pass is a plain scan, and the
  // clusters then never depend on the order cells were found in.
  std::vector<uint8_t> is_frontier(static_cast<size_t>(w) * h, 0);
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) {
      if (!cls.Free(MapAt(map, ix, iy))) continue;
      if (coverage != nullptr && !coverage->Seen(ix, iy)) continue;
      for (const auto& d : k4) {
        if (Open(map, coverage, cls, ix + d[0], iy + d[1])) {
          is_frontier[static_cast<size_t>(iy) * w + ix] = 1;
          break;
        }
      }
    }
  }
  // 8-connected clusters by breadth-first search in scan order.
  std::vector<uint8_t> visited(is_frontier.size(), 0);
  std::vector<planning::Cell> queue;
  const double res = map.resolution_m;
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) {
      const size_t i0 = static_cast<size_t>(iy) * w + ix;
      if (!is_frontier[i0] || visited[i0]) continue;
      queue.assign(1, {ix, iy});
      visited[i0] = 1;
      for (size_t q = 0; q < queue.size(); ++q) {
        const planning::Cell c = queue[q];
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = c.x + dx, ny = c.y + dy;
            if ((dx == 0 && dy == 0) || !InMap(map, nx, ny)) continue;
            const size_t ni = static_cast<size_t>(ny) * w + nx;
            if (!is_frontier[ni] || visited[ni]) continue;
            visited[ni] = 1;
            queue.push_back({nx, ny});
          }
        }
      }
      if (static_cast<int>(queue.size()) < params.min_cells) continue;
      for (auto& piece : Split(queue, MaxCells(params, res))) {
        if (static_cast<int>(piece.size()) < params.min_cells) continue;
        out.push_back(Describe(map, coverage, cls, std::move(piece)));
      }
    }
  }
  return out;
}

double OpenArea_m2(const planning::OccupancyView& map, const CoverageGrid* coverage, Point2 centre,
                   double radius_m, const CellClasses& classes) {
  if (map.width <= 0 || map.resolution_m <= 0) return 0;
  const double res = map.resolution_m;
  const double fx = (centre.x_m - map.origin_x_m) / res, fy = (centre.y_m - map.origin_y_m) / res;
  const double r = radius_m / res;
  const int ri = static_cast<int>(std::ceil(r));
  const int cx = static_cast<int>(std::floor(fx)), cy = static_cast<int>(std::floor(fy));
  int count = 0;
  for (int iy = cy - ri; iy <= cy + ri; ++iy) {
    for (int ix = cx - ri; ix <= cx + ri; ++ix) {
      const double ddx = ix + 0.5 - fx, ddy = iy + 0.5 - fy;
      if (ddx * ddx + ddy * ddy > r * r) continue;
      count += Open(map, coverage, classes, ix, iy);
    }
  }
  return count * res * res;
}

std::optional<ExploreTarget> ChooseFrontier(const std::vector<Frontier>& frontiers,
                                            const planning::OccupancyView& map,
                                            const CoverageGrid& coverage, RoutePlanner& planner,
                                            const Pose2& pose, const ExploreParams& params,
                                            const std::vector<Point2>& blacklist) {
  std::vector<int> order(frontiers.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return frontiers[a].cells.size() > frontiers[b].cells.size();
  });
  if (order.size() > params.max_candidates) order.resize(params.max_candidates);
  const double res = map.resolution_m;
  const CoverageGrid* cov =
      coverage.width() == map.width && coverage.height() == map.height ? &coverage : nullptr;
  std::optional<ExploreTarget> best;
  for (int fi : order) {
    const Frontier& f = frontiers[fi];
    const Point2 mid{map.origin_x_m + (f.middle.x + 0.5) * res,
                     map.origin_y_m + (f.middle.y + 0.5) * res};
    // Along the outward normal: forward from the middle while the cells are
    // cheap; or, for a frontier hugging a wall, back inward to the first
    // cheap cell within half the sensing radius (the strip is seen from there).
    const planning::CostGrid& cg = planner.costmap();
    Point2 outward = f.outward;
    auto along = [&](int k) {
      return Point2{mid.x_m + outward.x_m * k * res, mid.y_m + outward.y_m * k * res};
    };
    auto cheap = [&](Point2 p) {
      const auto cell = cg.WorldToCell(p);
      // Open floor has its own (higher) cost but is far from every wall.
      return cell && (cg.at(*cell) <= params.max_goal_cost || planner.OpenFloor(p));
    };
    if (f.outward.x_m == 0 && f.outward.y_m == 0) {
      // No side to push to (a closed loop of frontier): away from the robot.
      const double dx = mid.x_m - pose.x_m, dy = mid.y_m - pose.y_m, d = std::hypot(dx, dy);
      if (d > 0) outward = {dx / d, dy / d};
    }
    std::optional<Point2> goal;
    if (cheap(mid)) {
      goal = mid;
      const int steps = static_cast<int>(params.push_m / res);
      for (int k = 1; k <= steps && cheap(along(k)); ++k) goal = along(k);
    } else {
      const int back = static_cast<int>(0.5 * params.sense_radius_m / res);
      for (int k = 1; k <= back && !goal; ++k) {
        if (cheap(along(-k))) goal = along(-k);
      }
    }
    if (!goal) continue;
    bool banned = false;
    for (const Point2& b : blacklist) {
      banned |= std::hypot(b.x_m - goal->x_m, b.y_m - goal->y_m) < params.blacklist_radius_m;
    }
    if (banned) continue;
    const double gain =
        OpenArea_m2(map, cov, *goal, params.sense_radius_m, params.frontier.classes);
    if (gain < params.min_gain_m2) continue;
    auto route = planner.Plan({pose.x_m, pose.y_m}, *goal);
    if (!route) continue;
    double turn = 0;
    for (size_t i = 1; i < route->points.size(); ++i) {
      const Point2 a = route->points[i - 1], b = route->points[i];
      if (std::hypot(b.x_m - a.x_m, b.y_m - a.y_m) < 1e-6) continue;
      turn = std::fabs(WrapAngle(std::atan2(b.y_m - a.y_m, b.x_m - a.x_m) - pose.theta_rad));
      break;
    }
    const double utility =
        params.info_weight_per_m * gain - route->cost_m - params.turn_weight_m_per_rad * turn;
    if (!best || utility > best->utility) {
      best = ExploreTarget{fi, *goal, std::move(*route), gain, utility};
    }
  }
  return best;
}

}  // namespace khep::control
