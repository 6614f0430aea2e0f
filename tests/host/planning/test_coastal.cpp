// tests/host/planning coastal navigation: a bay in a long wall, its mouth
// open floor. The route from one side of the mouth to the other takes the
// crossing when the odometry alone stays within the budget on it, and runs
// round the bay's walls when it would not; the budget decides.
#include <cmath>
#include <vector>

#include "khep/planning/astar.hpp"
#include "khep/planning/coastal.hpp"
#include "khep/planning/costmap.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace pl = khep::planning;

// 2 x 1 m at 10 mm. Solid below y = 50 cells except the bay: x in
// [60, 60 + gap), y in [10, 50). Above y = 50, and in the bay, free.
struct Bay {
  pl::CostGrid grid;
  pl::SightLayer layer;
  explicit Bay(int gap) : grid(200, 100, 0.01) {
    auto solid = [gap](int x, int y) {
      if (x < 0 || y < 0 || x >= 200 || y >= 100) return true;
      return y < 50 && !(x >= 60 && x < 60 + gap && y >= 10);
    };
    for (int y = 0; y < 100; y++)
      for (int x = 0; x < 200; x++)
        if (solid(x, y)) grid.set(x, y, pl::kLethal);
    // The layer a straight wall gives (Localisability): free cells within
    // 3 cells of a wall know the distance to it to 3 mm and nothing along
    // it; the others nothing. No cell pins both directions.
    layer.width = 200;
    layer.height = 100;
    layer.resolution_m = 0.01;
    layer.weak_sd_m.assign(200 * 100, pl::SightLayer::kUnconstrained);
    layer.strong_sd_m.assign(200 * 100, pl::SightLayer::kUnconstrained);
    for (int y = 0; y < 100; y++) {
      for (int x = 0; x < 200; x++) {
        if (solid(x, y)) continue;
        bool near = false;
        for (int dy = -3; dy <= 3; dy++)
          for (int dx = -3; dx <= 3; dx++) near = near || solid(x + dx, y + dy);
        if (near) layer.strong_sd_m[static_cast<size_t>(y) * 200 + x] = 0.003f;
      }
    }
  }
};

// sd(d) = sqrt(5 mm^2 + (0.1 rad * d)^2): the heading error the robot
// leaves the wall with, alone. Budget 20 mm: d <= sqrt(20^2 - 5^2) / 0.1 =
// 194 mm of open floor; 60 mm: 598 mm.
pl::CoastalParams Params() {
  pl::CoastalParams p;
  p.enabled = true;
  p.trans_var_m2_per_m = 0;
  p.heading_var_rad2_per_m = 0;
  p.heading_var_rad2_per_rad = 0;
  p.heading_sd0_rad = 0.1;
  p.start_sd_m = 0.005;
  p.uncertainty_weight = 0;
  return p;
}

// Lowest row the path reaches: 50 or more stays at the mouth.
int LowestRow(const std::vector<pl::Cell>& cells) {
  int lo = 1000;
  for (const pl::Cell& c : cells) lo = std::min(lo, c.y);
  return lo;
}

void test_growth_model(void** state) {
  (void)state;
  pl::CoastalPlanner cp;
  const Bay bay(20);
  cp.SetLayer(bay.grid, bay.layer, Params());
  assert_true(std::fabs(cp.SdAfter_m(0) - 0.005) < 1e-9);
  assert_true(std::fabs(cp.SdAfter_m(0.3) - std::sqrt(0.005 * 0.005 + 0.03 * 0.03)) < 1e-9);
  assert_true(std::fabs(cp.MaxOpen_m(0.02) - 0.19365) < 1e-4);
  assert_true(cp.MaxOpen_m(0.004) == 0);  // the start spread alone exceeds it
  // Classes: beside the wall, at the mouth's middle, deep in the open.
  assert_int_equal(static_cast<int>(cp.SightAt({20, 51})), static_cast<int>(pl::Sight::kWall));
  assert_int_equal(static_cast<int>(cp.SightAt({70, 51})), static_cast<int>(pl::Sight::kOpen));
  assert_int_equal(static_cast<int>(cp.SightAt({100, 98})), static_cast<int>(pl::Sight::kWall));
  assert_int_equal(static_cast<int>(cp.SightAt({100, 80})), static_cast<int>(pl::Sight::kOpen));
}

// A 15-cell mouth: about 9 cells (90 mm) of it are beyond the walls'
// 3 cells, within the 194 mm the 20 mm budget allows. Taken, as A* would.
void test_short_crossing_taken(void** state) {
  (void)state;
  const Bay bay(15);
  pl::CoastalPlanner cp;
  cp.SetLayer(bay.grid, bay.layer, Params());
  const pl::PlanResult r = cp.Plan(bay.grid, {20, 51}, {180, 51}, 0.02);
  assert_true(r.ok());
  assert_int_equal(static_cast<int>(r.method), static_cast<int>(pl::SearchMethod::kCoastal));
  assert_true(LowestRow(r.cells) >= 50);
  assert_true(cp.PeakSd_m(r.cells) <= 0.02);
  pl::AStar astar;
  const pl::PlanResult plain = astar.Plan(bay.grid, {20, 51}, {180, 51});
  assert_true(plain.ok());
  assert_int_equal(static_cast<int>(r.cost), static_cast<int>(plain.cost));
}

// A 60-cell mouth: 54 cells (540 mm) of open floor on the straight line,
// beyond 194 mm. Refused: the route follows the bay's walls down and back
// up, and its spread stays within the budget; A*'s straight line does not.
void test_long_crossing_refused(void** state) {
  (void)state;
  const Bay bay(60);
  pl::CoastalPlanner cp;
  cp.SetLayer(bay.grid, bay.layer, Params());
  const pl::PlanResult r = cp.Plan(bay.grid, {20, 51}, {180, 51}, 0.02);
  assert_true(r.ok());
  assert_true(LowestRow(r.cells) < 40);  // into the bay
  assert_true(cp.PeakSd_m(r.cells) <= 0.02);
  pl::AStar astar;
  const pl::PlanResult plain = astar.Plan(bay.grid, {20, 51}, {180, 51});
  assert_true(plain.ok());
  assert_true(LowestRow(plain.cells) >= 50);
  assert_true(cp.PeakSd_m(plain.cells) > 0.02);
  assert_true(r.cost > plain.cost);
  // Down the bay's side and up the other: at least 2 x 20 cells more than
  // the straight line.
  assert_true(r.cells.size() > plain.cells.size() + 40);
}

// The same 60-cell mouth with a 60 mm budget (598 mm of open floor): the
// crossing is within it, so it is taken.
void test_budget_decides(void** state) {
  (void)state;
  const Bay bay(60);
  pl::CoastalPlanner cp;
  cp.SetLayer(bay.grid, bay.layer, Params());
  const pl::PlanResult wide = cp.Plan(bay.grid, {20, 51}, {180, 51}, 0.06);
  assert_true(wide.ok());
  assert_true(LowestRow(wide.cells) >= 50);
  // A budget below the start spread leaves no way to cross any open cell,
  // and the goal is only reachable over open floor here: no route.
  pl::CoastalParams p = Params();
  cp.SetLayer(bay.grid, bay.layer, p);
  const pl::PlanResult none = cp.Plan(bay.grid, {20, 51}, {100, 80}, 0.02);
  assert_false(none.ok());
  assert_int_equal(static_cast<int>(none.status), static_cast<int>(pl::PlanStatus::kUnreachable));
}

// With a weight on the spread, a route beside the walls wins over an equally
// long one across the open: 40 cells from the wall vs 3, both straight.
void test_uncertainty_cost_prefers_the_wall(void** state) {
  (void)state;
  const Bay bay(60);
  pl::CoastalParams p = Params();
  p.uncertainty_weight = 1.0;
  pl::CoastalPlanner cp;
  cp.SetLayer(bay.grid, bay.layer, p);
  const pl::PlanResult r = cp.Plan(bay.grid, {130, 52}, {190, 52}, 0.06);
  assert_true(r.ok());
  // No open floor at all on the straight line along the wall.
  assert_true(cp.PeakSd_m(r.cells) <= 0.0051);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_growth_model),
      cmocka_unit_test(test_short_crossing_taken),
      cmocka_unit_test(test_long_crossing_refused),
      cmocka_unit_test(test_budget_decides),
      cmocka_unit_test(test_uncertainty_cost_prefers_the_wall),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
