// control/frontier and control/route on hand-made grids: frontier cells and
// clusters from unknown occupancy and from coverage, line of sight in the
// coverage, the frontier choice, and routes in metres.
#include <cmath>
#include <cstdio>

#include "khep/control/frontier.hpp"
#include "khep/control/route.hpp"
#include "khep/mapping/map_io.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::control;
using khep::Pose2;
using khep::mapping::MapImage;
namespace planning = khep::planning;

MapImage Grid(int w, int h, uint8_t fill, double res = 0.01) {
  MapImage m;
  m.width = w;
  m.height = h;
  m.resolution_m = res;
  m.cells.assign(static_cast<size_t>(w) * h, fill);
  return m;
}
void Set(MapImage* m, int x, int y, uint8_t v) {
  m->cells[static_cast<size_t>(y) * m->width + x] = v;
}
void Box(MapImage* m) {
  for (int x = 0; x < m->width; ++x) Set(m, x, 0, 100), Set(m, x, m->height - 1, 100);
  for (int y = 0; y < m->height; ++y) Set(m, 0, y, 100), Set(m, m->width - 1, y, 100);
}

void test_frontier_between_known_and_unknown(void** state) {
  (void)state;
  MapImage m = Grid(20, 10, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 10; x < 20; ++x) Set(&m, x, y, 255);
  const auto fs = FindFrontiers(planning::ViewOf(m), nullptr);
  assert_int_equal(fs.size(), 1);
  assert_int_equal(fs[0].cells.size(), 10);
  for (const auto& c : fs[0].cells) assert_int_equal(c.x, 9);
  assert_true(std::fabs(fs[0].outward.x_m - 1) < 1e-12);
  assert_true(std::fabs(fs[0].centroid.x_m - 0.095) < 1e-12);
  assert_true(std::fabs(fs[0].centroid.y_m - 0.05) < 1e-12);
  assert_true(std::fabs(fs[0].length_m - 0.10) < 1e-12);
}

void test_clusters_walls_and_small_pockets(void** state) {
  (void)state;
  MapImage m = Grid(30, 12, 0);
  Box(&m);
  // Pocket A: unknown 4x4 at the bottom left; pocket B: at the top right.
  for (int y = 1; y < 5; ++y)
    for (int x = 1; x < 5; ++x) Set(&m, x, y, 255);
  for (int y = 7; y < 11; ++y)
    for (int x = 24; x < 29; ++x) Set(&m, x, y, 255);
  // Pocket C: unknown behind a wall, reachable only through occupied cells.
  for (int y = 4; y < 8; ++y) Set(&m, 14, y, 100), Set(&m, 16, y, 100);
  Set(&m, 15, 4, 100);
  Set(&m, 15, 7, 100);
  Set(&m, 15, 5, 255);
  Set(&m, 15, 6, 255);
  // Pocket D: a single unknown cell: 4 frontier cells, dropped with min_cells 5.
  Set(&m, 10, 9, 255);
  FrontierParams p;
  p.min_cells = 5;
  const auto fs = FindFrontiers(planning::ViewOf(m), nullptr, p);
  assert_int_equal(fs.size(), 2);
  // Scan order: pocket A's cluster starts in row 1, B's in row 6.
  assert_true(fs[0].centroid.x_m < 0.1 && fs[1].centroid.x_m > 0.2);
  assert_true(fs[0].outward.x_m < 0 && fs[0].outward.y_m < 0);  // toward the pocket
  assert_true(fs[1].outward.x_m > 0 && fs[1].outward.y_m > 0);
  p.min_cells = 1;
  assert_int_equal(FindFrontiers(planning::ViewOf(m), nullptr, p).size(), 3);
}

void test_coverage_ring_and_line_of_sight(void** state) {
  (void)state;
  MapImage m = Grid(40, 40, 0);
  CoverageGrid cov = CoverageGrid::Like(planning::ViewOf(m));
  const auto view = planning::ViewOf(m);
  const int marked = cov.MarkDisc({0.2, 0.2}, 0.1, &view);
  assert_true(std::abs(marked - 314) < 12);  // pi r^2 in cells
  assert_int_equal(cov.seen_count(), static_cast<size_t>(marked));
  assert_int_equal(cov.MarkDisc({0.2, 0.2}, 0.1, &view), 0);
  // The ring of frontier around the disc comes in contiguous arcs of at most
  // 0.3 m, each with its outward normal pointing away from the centre.
  const auto fs = FindFrontiers(view, &cov);
  assert_true(fs.size() >= 2 && fs.size() <= 4);
  size_t ring = 0;
  for (const auto& f : fs) {
    ring += f.cells.size();
    assert_true(f.length_m <= 0.3 + 1e-9);
    for (const auto& c : f.cells) {
      const double d = std::hypot((c.x + 0.5) * 0.01 - 0.2, (c.y + 0.5) * 0.01 - 0.2);
      assert_true(d > 0.08 && d <= 0.1);
    }
    const double mx = (f.middle.x + 0.5) * 0.01 - 0.2, my = (f.middle.y + 0.5) * 0.01 - 0.2;
    assert_true(f.outward.x_m * mx + f.outward.y_m * my > 0.5 * std::hypot(mx, my));
  }
  FrontierParams whole;
  whole.max_length_m = 10;
  const auto one = FindFrontiers(view, &cov, whole);
  assert_int_equal(one.size(), 1);
  assert_int_equal(one[0].cells.size(), ring);
  assert_true(std::fabs(one[0].centroid.x_m - 0.2) < 0.005);
  // From the middle of the disc, the chosen goal lies in the unseen space.
  RoutePlanner planner;
  planner.SetMap(view);
  const auto t = ChooseFrontier(fs, view, cov, planner, {0.2, 0.2, 0}, ExploreParams{});
  assert_true(t.has_value());
  assert_true(std::hypot(t->goal.x_m - 0.2, t->goal.y_m - 0.2) > 0.1);
  // A wall at x = 25 cells hides what lies behind it.
  MapImage w = Grid(40, 40, 0);
  for (int y = 0; y < 40; ++y) Set(&w, 25, y, 100);
  const auto wview = planning::ViewOf(w);
  CoverageGrid c2 = CoverageGrid::Like(wview);
  c2.MarkDisc({0.2, 0.2}, 0.1, &wview);
  assert_true(c2.Seen(24, 20));
  assert_true(c2.Seen(25, 20));  // the wall face itself
  assert_false(c2.Seen(27, 20));
  // Copy into a coarser grid by cell centres.
  CoverageGrid coarse(20, 20, 0.02, 0, 0);
  coarse.CopySeenFrom(cov);
  assert_true(coarse.Seen(10, 10));
  assert_false(coarse.Seen(0, 0));
}

void test_choose_prefers_near_and_honours_blacklist(void** state) {
  (void)state;
  // 1.2 m x 0.3 m box; the middle third is covered; open space both sides.
  MapImage m = Grid(120, 30, 0);
  Box(&m);
  const auto view = planning::ViewOf(m);
  CoverageGrid cov = CoverageGrid::Like(view);
  for (int y = 0; y < 30; ++y)
    for (int x = 40; x < 80; ++x) cov.MarkSeen(x, y);
  RoutePlanner planner;
  planner.SetMap(view);
  const auto fs = FindFrontiers(view, &cov);
  assert_int_equal(fs.size(), 2);
  const Pose2 pose{0.5, 0.15, 0};  // nearer the left frontier (x = 0.40)
  ExploreParams p;
  const auto t = ChooseFrontier(fs, view, cov, planner, pose, p);
  assert_true(t.has_value());
  std::printf("choose: goal (%.3f, %.3f), gain %.4f m2, cost %.3f m, utility %.3f\n", t->goal.x_m,
              t->goal.y_m, t->gain_m2, t->route.cost_m, t->utility);
  assert_true(t->goal.x_m < 0.40 && t->goal.x_m > 0.30);  // pushed into the unseen side
  assert_true(t->gain_m2 > 0.01);
  assert_true(std::fabs(t->route.points.front().x_m - 0.5) < 1e-12);
  // Facing right, the nearer-but-behind frontier still wins on cost, but
  // blacklisting it sends the robot right.
  const auto t2 = ChooseFrontier(fs, view, cov, planner, pose, p, {t->goal});
  assert_true(t2.has_value());
  assert_true(t2->goal.x_m > 0.80);
  // Everything covered: nothing to explore.
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 120; ++x) cov.MarkSeen(x, y);
  assert_int_equal(FindFrontiers(view, &cov).size(), 0);
}

void test_route_goes_around_a_wall_and_keeps_exact_ends(void** state) {
  (void)state;
  MapImage m = Grid(100, 60, 0);
  Box(&m);
  for (int y = 0; y < 45; ++y) Set(&m, 50, y, 100);  // wall with a gap at the top
  RoutePlanner planner;
  planner.SetMap(planning::ViewOf(m));
  const Point2 from{0.2033, 0.1017}, to{0.8044, 0.1011};
  const auto r = planner.Plan(from, to);
  assert_true(r.has_value());
  assert_true(r->points.front().x_m == from.x_m && r->points.front().y_m == from.y_m);
  assert_true(r->points.back().x_m == to.x_m && r->points.back().y_m == to.y_m);
  assert_true(r->points.size() >= 4);  // it bends over the wall
  double top = 0;
  for (const auto& p : r->points) top = std::fmax(top, p.y_m);
  assert_true(top > 0.45);
  assert_true(r->length_m > 2 * std::hypot(0.3, 0.35));  // via the gap at y >= 0.45
  assert_true(std::fabs(planner.Cost(from, to) - r->cost_m) < 1e-9);
  // Close the gap: no route.
  for (int y = 45; y < 60; ++y) Set(&m, 50, y, 100);
  planner.SetMap(planning::ViewOf(m));
  assert_false(planner.Plan(from, to).has_value());
  assert_true(planner.Cost(from, to) == planning::kNoPath);
  // A goal inside the inflation is snapped to a free cell.
  const auto s = planner.Plan(from, {0.2, 0.015});
  assert_true(s.has_value() && s->goal_snapped);
  assert_true(planner.Free(s->points.back()));
}

// Open floor costs more (RouteParams::open_floor_cost): from corner to
// corner of an empty room the route runs along the walls, where the IR sees
// them, instead of across the middle; with the cost off it cuts across.
void test_route_keeps_to_the_walls_over_open_floor(void** state) {
  (void)state;
  MapImage m = Grid(100, 80, 0);
  Box(&m);
  const Point2 from{0.10, 0.10}, to{0.90, 0.70};
  double open_share[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    RouteParams rp;
    rp.open_floor_cost = k == 0 ? 24 : 0;
    RoutePlanner planner(rp);
    planner.SetMap(planning::ViewOf(m));
    assert_true(planner.OpenFloor({0.5, 0.4}) == (k == 0));
    assert_false(planner.OpenFloor({0.07, 0.4}));  // within the IR's reach of a wall
    const auto r = planner.Plan(from, to);
    assert_true(r.has_value());
    // Share of the route's length over cells more than 10 cm from every wall.
    double open_m = 0;
    for (size_t i = 1; i < r->points.size(); ++i) {
      const Point2 a = r->points[i - 1], b = r->points[i];
      const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      for (int j = 0; j < 100; ++j) {
        const double t = (j + 0.5) / 100;
        const double x = a.x_m + t * (b.x_m - a.x_m), y = a.y_m + t * (b.y_m - a.y_m);
        const double wall = std::fmin(std::fmin(x - 0.01, 0.99 - x), std::fmin(y - 0.01, 0.79 - y));
        if (wall > 0.10) open_m += len / 100;
      }
    }
    open_share[k] = open_m / r->length_m;
    std::printf("open floor cost %d: route %.2f m, %.0f %% of it over open floor\n",
                static_cast<int>(rp.open_floor_cost), r->length_m, 100 * open_share[k]);
  }
  assert_true(open_share[0] < 0.1);
  assert_true(open_share[1] > 0.5);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_frontier_between_known_and_unknown),
      cmocka_unit_test(test_clusters_walls_and_small_pockets),
      cmocka_unit_test(test_coverage_ring_and_line_of_sight),
      cmocka_unit_test(test_choose_prefers_near_and_honours_blacklist),
      cmocka_unit_test(test_route_goes_around_a_wall_and_keeps_exact_ends),
      cmocka_unit_test(test_route_keeps_to_the_walls_over_open_floor),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
