#include "khep/control/route.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace khep::control {

planning::CostmapOptions RouteCostmapOptions() {
  planning::CostmapOptions o;
  o.inflation_margin_m = 0.02;
  return o;
}

bool RoutePlanner::Clear(Point2 a, Point2 b) const {
  const auto ca = costmap_.WorldToCell(a), cb = costmap_.WorldToCell(b);
  return ca && cb && planning::LineOfSight(costmap_, *ca, *cb);
}

void RoutePlanner::SetSightLayer(const planning::SightLayer& layer) {
  sight_ = layer;
  coastal_ = planning::CoastalPlanner();
  if (has_map()) coastal_.SetLayer(costmap_, sight_, params_.coastal);
}

void RoutePlanner::SetMap(const planning::OccupancyView& map) {
  costmap_ = planning::BuildCostmap(map, params_.costmap);
  if (!sight_.empty()) coastal_.SetLayer(costmap_, sight_, params_.coastal);
  open_floor_.clear();
  const planning::CostmapOptions& o = params_.costmap;
  if (params_.open_floor_cost == 0 || costmap_.width() == 0 || o.wall_cost_max <= 0 ||
      o.wall_cost_decay_m <= 0 || params_.open_floor_beyond_m > o.wall_cost_range_m) {
    return;
  }
  // The wall cost at open_floor_beyond_m past the inflation: every cell
  // cheaper than that lies farther from the walls.
  const double edge = o.wall_cost_max * (1 << planning::kCostUnitShift) *
                      std::exp(-params_.open_floor_beyond_m / o.wall_cost_decay_m);
  const int edge_cost = static_cast<int>(std::lround(edge));
  const uint8_t open = std::min(params_.open_floor_cost, planning::kMaxCost);
  std::vector<uint8_t> v(static_cast<size_t>(costmap_.width()) * costmap_.height());
  open_floor_.assign(v.size(), 0);
  for (int iy = 0; iy < costmap_.height(); ++iy) {
    for (int ix = 0; ix < costmap_.width(); ++ix) {
      const size_t i = static_cast<size_t>(iy) * costmap_.width() + ix;
      const uint8_t c = costmap_.at(ix, iy);
      open_floor_[i] = c < planning::kInflated && c < edge_cost;
      v[i] = open_floor_[i] ? std::max(c, open) : c;
    }
  }
  costmap_.Assign(v);
}

// Smoothing respects cell costs only up to the costliest cell of the
// stretch it replaces; a path that starts on open floor, runs along a wall
// and ends on open floor would be pulled straight back across the floor.
// So the path is smoothed in runs: open floor and the rest apart, each run
// ending on the first cell of the next (the path stays connected).
std::vector<planning::Cell> RoutePlanner::Smooth(const std::vector<planning::Cell>& cells) const {
  if (open_floor_.empty() || cells.size() < 3)
    return planning::SmoothPath(costmap_, cells, params_.smooth);
  auto open = [&](planning::Cell c) {
    return open_floor_[static_cast<size_t>(c.y) * costmap_.width() + c.x] != 0;
  };
  std::vector<planning::Cell> out;
  size_t begin = 0;
  while (begin < cells.size()) {
    size_t end = begin + 1;  // one past the run
    while (end < cells.size() && open(cells[end]) == open(cells[begin])) ++end;
    const size_t last = std::min(end, cells.size() - 1);  // the next run's first cell
    const std::vector<planning::Cell> run(cells.begin() + static_cast<std::ptrdiff_t>(begin),
                                          cells.begin() + static_cast<std::ptrdiff_t>(last) + 1);
    const std::vector<planning::Cell> smooth = planning::SmoothPath(costmap_, run, params_.smooth);
    for (const planning::Cell& c : smooth) {
      if (out.empty() || out.back() != c) out.push_back(c);
    }
    begin = end;
  }
  return out;
}

bool RoutePlanner::OpenFloor(Point2 p) const {
  if (open_floor_.empty()) return false;
  const auto c = costmap_.WorldToCell(p);
  return c && open_floor_[static_cast<size_t>(c->y) * costmap_.width() + c->x] != 0;
}

std::optional<planning::Cell> RoutePlanner::SnapCell(Point2 p, bool* snapped) const {
  *snapped = false;
  const auto c = costmap_.WorldToCell(p);
  if (!c) return std::nullopt;
  if (!costmap_.Blocked(*c)) return c;
  *snapped = true;
  return planning::NearestFreeCell(costmap_, *c, params_.snap_radius_cells);
}

bool RoutePlanner::Free(Point2 p) const {
  const auto c = costmap_.WorldToCell(p);
  return c && !costmap_.Blocked(*c);
}

std::optional<Point2> RoutePlanner::Snap(Point2 p) const {
  bool snapped = false;
  const auto c = SnapCell(p, &snapped);
  if (!c) return std::nullopt;
  return snapped ? costmap_.CellToWorld(*c) : p;
}

namespace {

// The 8-connected cells of the segment a-b (Bresenham), a and b included.
void AppendLine(planning::Cell a, planning::Cell b, std::vector<planning::Cell>* out) {
  const int dx = std::abs(b.x - a.x), dy = -std::abs(b.y - a.y);
  const int sx = a.x < b.x ? 1 : -1, sy = a.y < b.y ? 1 : -1;
  int err = dx + dy;
  planning::Cell c = a;
  for (;;) {
    if (out->empty() || out->back() != c) out->push_back(c);
    if (c == b) return;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      c.x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      c.y += sy;
    }
  }
}

}  // namespace

std::vector<planning::Cell> RoutePlanner::SmoothCoastal(const std::vector<planning::Cell>& cells,
                                                        double budget_m) const {
  if (cells.size() < 3) return cells;
  auto open = [&](planning::Cell c) { return coastal_.SightAt(c) == planning::Sight::kOpen; };
  std::vector<planning::Cell> out;
  size_t begin = 0;
  while (begin < cells.size()) {
    size_t end = begin + 1;
    while (end < cells.size() && open(cells[end]) == open(cells[begin])) ++end;
    const size_t last = std::min(end, cells.size() - 1);
    const std::vector<planning::Cell> run(cells.begin() + static_cast<std::ptrdiff_t>(begin),
                                          cells.begin() + static_cast<std::ptrdiff_t>(last) + 1);
    for (const planning::Cell& c : planning::SmoothPath(costmap_, run, params_.smooth)) {
      if (out.empty() || out.back() != c) out.push_back(c);
    }
    begin = end;
  }
  std::vector<planning::Cell> walked;
  for (size_t i = 1; i < out.size(); ++i) AppendLine(out[i - 1], out[i], &walked);
  return coastal_.PeakSd_m(walked) <= budget_m ? out : cells;
}

std::optional<Route> RoutePlanner::Plan(Point2 from, Point2 to, double budget_m) {
  if (!has_map()) return std::nullopt;
  Route route;
  const auto a = SnapCell(from, &route.start_snapped);
  const auto b = SnapCell(to, &route.goal_snapped);
  if (!a || !b) return std::nullopt;
  ++plans_;
  // Cell costs on: the path keeps off walls where there is room, which the
  // pose error and the IR's blind flanks need more than a shorter path.
  planning::PlanResult r = astar_.Plan(costmap_, *a, *b, params_.astar);
  if (!r.ok()) return std::nullopt;
  bool coastal_path = false;
  const double budget = budget_m > 0 ? budget_m : params_.coastal.budget_m;
  if (coastal() &&
      (params_.coastal.uncertainty_weight > 0 || coastal_.PeakSd_m(r.cells) > budget)) {
    planning::PlanResult c = coastal_.Plan(costmap_, *a, *b, budget, params_.astar.use_cell_costs);
    if (c.ok()) {
      r = std::move(c);
      coastal_path = true;
      ++coastal_routes_;
    } else {
      ++coastal_fallbacks_;
    }
  }
  route.cost_m = static_cast<double>(r.cost) / planning::kStraightCost * costmap_.resolution_m();
  route.points =
      planning::ToWorld(costmap_, coastal_path ? SmoothCoastal(r.cells, budget) : Smooth(r.cells));
  if (route.points.size() == 1) route.points.push_back(route.points.front());
  // The exact ends: a robot pose is inside its start cell, and the goal cell
  // holds the goal, so the end segments stay within half a cell of the
  // line-of-sight-checked ones.
  if (!route.start_snapped)
    route.points.front() = from;
  else
    route.points.insert(route.points.begin(), from);
  if (!route.goal_snapped) route.points.back() = to;
  route.length_m = planning::PolylineLength_m(route.points);
  return route;
}

double RoutePlanner::Cost(Point2 from, Point2 to) {
  if (!has_map()) return planning::kNoPath;
  bool sa = false, sb = false;
  const auto a = SnapCell(from, &sa);
  const auto b = SnapCell(to, &sb);
  if (!a || !b) return planning::kNoPath;
  ++plans_;
  const planning::PlanResult r = astar_.Plan(costmap_, *a, *b, params_.astar);
  if (!r.ok()) return planning::kNoPath;
  return static_cast<double>(r.cost) / planning::kStraightCost * costmap_.resolution_m();
}

}  // namespace khep::control
