// Line of sight and smoothing: shortcuts never touch a blocked cell (checked
// by dense sampling, independent of the supercover walk), the path keeps its
// ends, gets no longer and has fewer turns, and respects the cost rule.
#include <cmath>
#include <random>
#include <vector>

#include "khep/planning/astar.hpp"
#include "khep/planning/smooth.hpp"
#include "reference.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::planning;
using khep::planning::testing::RandomGrid;

// The worst cell value met by the segment between two cell centres,
// sampled every 1/2000 of a cell. A sample exactly on a cell edge or corner
// belongs to every cell touching it.
uint8_t SampledWorst(const CostGrid& g, Cell a, Cell b) {
  const double ax = a.x + 0.5, ay = a.y + 0.5, bx = b.x + 0.5, by = b.y + 0.5;
  const double len = std::hypot(bx - ax, by - ay);
  const int n = std::max(1, static_cast<int>(len * 2000));
  uint8_t worst = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    const double x = ax + t * (bx - ax), y = ay + t * (by - ay);
    const double fx = std::floor(x), fy = std::floor(y);
    const bool on_x = std::fabs(x - std::round(x)) < 1e-12;
    const bool on_y = std::fabs(y - std::round(y)) < 1e-12;
    for (int ox = on_x ? -1 : 0; ox <= 0; ++ox) {
      for (int oy = on_y ? -1 : 0; oy <= 0; ++oy) {
        const int cx = static_cast<int>(on_x ? std::round(x) : fx) + ox;
        const int cy = static_cast<int>(on_y ? std::round(y) : fy) + oy;
        worst = std::max(worst, g.at(cx, cy));
      }
    }
  }
  return worst;
}

// When LineOfSight says yes, no sample of the segment lies in a blocked
// cell; and it says yes for clear straight and diagonal lines.
void test_line_of_sight_is_sound(void** state) {
  (void)state;
  std::mt19937 rng(4);
  int yes = 0, no = 0;
  for (int n = 0; n < 200; ++n) {
    const CostGrid g = RandomGrid(rng, 30, 30, 0.08, n % 2 == 0);
    std::uniform_int_distribution<int> u(0, 29);
    for (int q = 0; q < 40; ++q) {
      const Cell a{u(rng), u(rng)}, b{u(rng), u(rng)};
      const bool los = LineOfSight(g, a, b);
      const uint8_t worst = SampledWorst(g, a, b);
      if (los && worst > kMaxCost) {
        fail_msg("grid %d: (%d,%d)-(%d,%d) in sight but crosses a blocked cell", n, a.x, a.y, b.x,
                 b.y);
      }
      if (los) {
        assert_true(LineOfSight(g, b, a));  // symmetric
        // A limit below the worst sampled cost must refuse the line.
        if (worst > 0) assert_false(LineOfSight(g, a, b, static_cast<uint8_t>(worst - 1)));
      }
      (los ? yes : no)++;
    }
  }
  assert_true(yes > 1000 && no > 1000);  // both outcomes exercised
  CostGrid open(10, 10, 0.01);
  assert_true(LineOfSight(open, {0, 0}, {9, 9}));
  assert_true(LineOfSight(open, {0, 3}, {9, 3}));
  assert_true(LineOfSight(open, {1, 0}, {8, 9}));
  // Exactly through a corner with one side blocked: refused (no corner
  // cutting), even though neither end nor the diagonal cell is blocked.
  open.set(1, 0, kLethal);
  assert_false(LineOfSight(open, {0, 0}, {1, 1}));
  assert_false(LineOfSight(open, {0, 0}, {2, 2}));
  assert_true(LineOfSight(open, {0, 1}, {2, 1}));
  assert_false(LineOfSight(open, {0, 0}, {-1, 0}));  // outside the grid
}

// Smoothed A* paths: same ends, consecutive waypoints in line of sight, no
// blocked cell on any segment (dense sampling), no longer, fewer points.
void test_smoothed_paths_are_collision_free(void** state) {
  (void)state;
  std::mt19937 rng(12);
  AStar planner;
  int checked = 0;
  for (int n = 0; n < 150; ++n) {
    const CostGrid g = RandomGrid(rng, 60, 45, 0.05 + 0.25 * (n % 5) / 4.0, n % 3 == 0);
    const Cell s{0, 0}, t{59, 44};
    if (g.Blocked(s) || g.Blocked(t)) continue;
    const PlanResult r = planner.Plan(g, s, t);
    if (!r.ok()) continue;
    for (const bool respect : {true, false}) {
      SmoothOptions o;
      o.respect_cost = respect;
      const std::vector<Cell> wp = SmoothPath(g, r.cells, o);
      assert_true(wp.front() == s && wp.back() == t);
      assert_true(wp.size() <= r.cells.size());
      uint8_t path_worst = 0;
      for (Cell c : r.cells) path_worst = std::max(path_worst, g.at(c));
      double len = 0;
      for (size_t i = 1; i < wp.size(); ++i) {
        assert_true(LineOfSight(g, wp[i - 1], wp[i]) ||
                    (std::abs(wp[i].x - wp[i - 1].x) <= 1 && std::abs(wp[i].y - wp[i - 1].y) <= 1));
        const uint8_t worst = SampledWorst(g, wp[i - 1], wp[i]);
        if (worst > kMaxCost) fail_msg("grid %d: smoothed segment %zu hits a blocked cell", n, i);
        if (respect && worst > path_worst) {
          // Side cells of an original diagonal step may be costlier than the
          // path; anything else is a violation.
          if (std::abs(wp[i].x - wp[i - 1].x) > 1 || std::abs(wp[i].y - wp[i - 1].y) > 1) {
            fail_msg("grid %d: shortcut enters cost %d > path's %d", n, worst, path_worst);
          }
        }
        len += std::hypot(wp[i].x - wp[i - 1].x, wp[i].y - wp[i - 1].y);
      }
      assert_true(len <= r.length_cells() + 1e-9);
      ++checked;
    }
  }
  assert_true(checked > 100);
  // In free space the path collapses to its two ends.
  CostGrid open(50, 50, 0.01);
  const PlanResult r = planner.Plan(open, {0, 0}, {49, 20});
  const std::vector<Cell> wp = SmoothPath(open, r.cells);
  assert_int_equal(wp.size(), 2);
  assert_true(std::fabs(PolylineLength_m(ToWorld(open, wp)) - 0.01 * std::hypot(49, 20)) < 1e-12);
}

// Around one box the smoothed path has two or three turns, not a staircase.
void test_few_turns_around_a_box(void** state) {
  (void)state;
  CostGrid g(40, 40, 0.01);
  for (int y = 10; y < 30; ++y) {
    for (int x = 15; x < 25; ++x) g.set(x, y, kLethal);
  }
  AStar planner;
  const PlanResult r = planner.Plan(g, {20, 2}, {20, 37});
  assert_true(r.ok());
  const std::vector<Cell> wp = SmoothPath(g, r.cells);
  assert_true(wp.size() >= 3 && wp.size() <= 5);
  for (size_t i = 1; i < wp.size(); ++i) assert_true(LineOfSight(g, wp[i - 1], wp[i]));
  const std::vector<Cell> tiny{{0, 0}, {1, 1}};
  assert_int_equal(SmoothPath(g, tiny).size(), 2);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_line_of_sight_is_sound),
      cmocka_unit_test(test_smoothed_paths_are_collision_free),
      cmocka_unit_test(test_few_turns_around_a_box),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
