// A* cell by cell, jump point search and canonical A* (each forced, and the
// automatic choice) against textbook Dijkstra on many seeded random
// grids: optimal cost (integer model and real octile length), valid paths
// (no blocked cell, no corner cut), admissible heuristic, and every status.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "khep/planning/astar.hpp"
#include "reference.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::planning;
using khep::planning::testing::DijkstraAll;
using khep::planning::testing::DijkstraLength;
using khep::planning::testing::PathFault;
using khep::planning::testing::RandomGrid;

// The searches Plan can run, forced one by one (plus the automatic choice).
struct Search {
  const char* name;
  bool jump_points;
  PrunedSearch pruned;
};
constexpr Search kSearches[] = {
    {"cell by cell", false, PrunedSearch::kAuto},
    {"jump points", true, PrunedSearch::kJumpPoints},
    {"canonical", true, PrunedSearch::kCanonical},
    {"auto", true, PrunedSearch::kAuto},
};
AStarOptions OptionsFor(const Search& s) {
  AStarOptions o;
  o.jump_points = s.jump_points;
  o.pruned = s.pruned;
  return o;
}

Cell RandomFreeCell(std::mt19937& rng, const CostGrid& g) {
  std::uniform_int_distribution<int> ux(0, g.width() - 1), uy(0, g.height() - 1);
  for (;;) {
    const Cell c{ux(rng), uy(rng)};
    if (!g.Blocked(c)) return c;
  }
}

// One query checked against the integer Dijkstra: same reachability, same
// optimal cost, a valid path.
void CheckOptimal(AStar& planner, const CostGrid& g, Cell s, Cell t, const AStarOptions& opt,
                  const std::vector<uint64_t>& dist_from_s, int grid_no) {
  const PlanResult r = planner.Plan(g, s, t, opt);
  const uint64_t want = dist_from_s[t.y * g.width() + t.x];
  if (want == UINT64_MAX) {
    if (r.status != PlanStatus::kUnreachable) {
      fail_msg("grid %d: (%d,%d)->(%d,%d) unreachable but got %s", grid_no, s.x, s.y, t.x, t.y,
               ToString(r.status));
    }
    return;
  }
  if (!r.ok()) {
    fail_msg("grid %d: (%d,%d)->(%d,%d): %s", grid_no, s.x, s.y, t.x, t.y, ToString(r.status));
  }
  const bool costs = opt.use_cell_costs;
  // A pruned search must not have fallen back to the cell-by-cell search,
  // and a forced one must be the one that ran.
  const bool jump_expected = opt.jump_points && (!costs || g.costly_cells() == 0);
  if (r.jump_points != jump_expected) fail_msg("grid %d: jump_points %d", grid_no, r.jump_points);
  if (jump_expected && opt.heuristic_weight == 1.0 && opt.pruned != PrunedSearch::kAuto) {
    const SearchMethod want_method = opt.pruned == PrunedSearch::kCanonical
                                         ? SearchMethod::kCanonical
                                         : SearchMethod::kJumpPoints;
    if (r.method != want_method) fail_msg("grid %d: ran %s", grid_no, ToString(r.method));
  }
  if (!jump_expected && r.method != SearchMethod::kCellByCell) {
    fail_msg("grid %d: ran %s", grid_no, ToString(r.method));
  }
  const char* fault = PathFault(g, r, s, t, costs);
  if (*fault) fail_msg("grid %d jps=%d: %s", grid_no, r.jump_points, fault);
  if (r.cost != want) {
    fail_msg("grid %d jps=%d: (%d,%d)->(%d,%d) cost %llu, Dijkstra %llu", grid_no, r.jump_points,
             s.x, s.y, t.x, t.y, static_cast<unsigned long long>(r.cost),
             static_cast<unsigned long long>(want));
  }
}

// Queries from one random free cell to `queries` others on a uniform-cost
// grid, each by every search, against one Dijkstra from the start.
void CheckEverySearch(AStar& planner, const CostGrid& g, std::mt19937* rng, int queries,
                      int grid_no) {
  const Cell s = RandomFreeCell(*rng, g);
  const auto dist = DijkstraAll(g, s, false, false);
  for (int q = 0; q < queries; ++q) {
    const Cell t = RandomFreeCell(*rng, g);
    for (const Search& search : kSearches) {
      CheckOptimal(planner, g, s, t, OptionsFor(search), dist, grid_no);
    }
  }
}

// Uniform-cost grids: every search returns the Dijkstra optimum, on 300 grids of 5..60 cells a side
// and 0..45 % blocked.
void test_optimal_vs_dijkstra_uniform(void** state) {
  (void)state;
  std::mt19937 rng(20240611);
  AStar planner;
  for (int n = 0; n < 300; ++n) {
    const int w = 5 + static_cast<int>(rng() % 56), h = 5 + static_cast<int>(rng() % 56);
    const double p = 0.45 * (n % 10) / 9.0;
    const CostGrid g = RandomGrid(rng, w, h, p, false);
    if (g.costly_cells() != 0) fail_msg("uniform grid has costly cells");
    CheckEverySearch(planner, g, &rng, 4, n);
  }
}

// Rooms and corridors (random rectangles of wall on 120 x 90 cells): long
// straight and diagonal jumps, many forced neighbours at wall ends.
void test_optimal_vs_dijkstra_structured(void** state) {
  (void)state;
  std::mt19937 rng(1234);
  AStar planner;
  for (int n = 0; n < 60; ++n) {
    CostGrid g(120, 90, 0.01);
    std::uniform_int_distribution<int> ux(0, 119), uy(0, 89), len(1, 40);
    for (int k = 0; k < 25 + n; ++k) {
      const int x0 = ux(rng), y0 = uy(rng);
      const bool horizontal = rng() % 2;
      const int w = horizontal ? len(rng) : 1 + static_cast<int>(rng() % 3);
      const int h = horizontal ? 1 + static_cast<int>(rng() % 3) : len(rng);
      for (int y = y0; y < std::min(90, y0 + h); ++y) {
        for (int x = x0; x < std::min(120, x0 + w); ++x) g.set(x, y, kLethal);
      }
    }
    CheckEverySearch(planner, g, &rng, 6, n);
  }
}

// A serpentine: the path is many times the octile distance, so f grows far
// past the lattice buckets (lattice_queue.hpp kSpill) and the searches run
// on their spill heaps; still the Dijkstra optimum.
void test_optimal_long_detours(void** state) {
  (void)state;
  std::mt19937 rng(77);
  AStar planner;
  for (int n = 0; n < 6; ++n) {
    const int w = 150 + static_cast<int>(rng() % 60), h = 60 + static_cast<int>(rng() % 40);
    CostGrid g(w, h, 0.01);
    // Walls every 3rd row, open at alternating ends, a few random holes.
    for (int y = 2; y < h; y += 3) {
      const bool open_right = (y / 3) % 2 == 0;
      for (int x = 0; x < w; ++x) {
        if (open_right ? x < w - 2 : x > 1) g.set(x, y, kLethal);
      }
      if (n % 2 == 1) g.set(static_cast<int>(rng() % w), y, 0);
    }
    for (int k = 0; k < w * h / 20; ++k) {  // clutter, as on a random map
      const int x = static_cast<int>(rng() % w), y = static_cast<int>(rng() % h);
      if (y % 3 != 2) g.set(x, y, kLethal);
    }
    CheckEverySearch(planner, g, &rng, 4, n);
  }
}

// Grids with cell costs: A* returns the optimum of the cost model.
void test_optimal_vs_dijkstra_with_costs(void** state) {
  (void)state;
  std::mt19937 rng(7);
  AStar planner;
  for (int n = 0; n < 200; ++n) {
    const int w = 5 + static_cast<int>(rng() % 40), h = 5 + static_cast<int>(rng() % 40);
    const CostGrid g = RandomGrid(rng, w, h, 0.3 * (n % 4) / 3.0, true);
    const Cell s = RandomFreeCell(rng, g);
    const auto dist = DijkstraAll(g, s, true, false);
    const auto dist_len = DijkstraAll(g, s, false, false);
    for (int q = 0; q < 4; ++q) {
      const Cell t = RandomFreeCell(rng, g);
      CheckOptimal(planner, g, s, t, AStarOptions{}, dist, n);
      for (const Search& search : kSearches) {  // ignoring the costs: shortest path
        AStarOptions len_only = OptionsFor(search);
        len_only.use_cell_costs = false;
        CheckOptimal(planner, g, s, t, len_only, dist_len, n);
      }
    }
  }
}

// The integer costs order paths as true octile lengths do: the path length
// equals a double-precision Dijkstra with real sqrt(2), including on a
// 300 x 300 grid where 10/14-style costs would be off.
void test_true_octile_length(void** state) {
  (void)state;
  std::mt19937 rng(99);
  AStar planner;
  for (int n = 0; n < 60; ++n) {
    const int side = n < 50 ? 20 + static_cast<int>(rng() % 40) : 300;
    const CostGrid g = RandomGrid(rng, side, side, 0.25, false);
    const Cell s = RandomFreeCell(rng, g), t = RandomFreeCell(rng, g);
    const double want = DijkstraLength(g, s, t);
    for (const Search& search : kSearches) {
      const PlanResult r = planner.Plan(g, s, t, OptionsFor(search));
      if (want < 0) {
        assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kUnreachable));
        continue;
      }
      assert_true(r.ok());
      if (std::fabs(r.length_cells() - want) > 1e-9 * want) {
        fail_msg("grid %d %s: length %.12f, Dijkstra %.12f", n, search.name, r.length_cells(),
                 want);
      }
    }
  }
}

// A diagonal between two blocked side cells, or past one, is refused.
void test_no_corner_cutting(void** state) {
  (void)state;
  AStar planner;
  for (const Search& search : kSearches) {
    const AStarOptions opt = OptionsFor(search);
    // . #      (1,1) is free, but (0,1) and (1,0) block the diagonal
    // # .      from (0,0): the goal is unreachable.
    CostGrid g(2, 2, 0.01);
    g.set(1, 0, kLethal);
    g.set(0, 1, kLethal);
    assert_int_equal(static_cast<int>(planner.Plan(g, {0, 0}, {1, 1}, opt).status),
                     static_cast<int>(PlanStatus::kUnreachable));
    // One side blocked: the path must go around it, 2 straight moves.
    CostGrid h(2, 2, 0.01);
    h.set(1, 0, kLethal);
    const PlanResult r = planner.Plan(h, {0, 0}, {1, 1}, opt);
    assert_true(r.ok());
    assert_int_equal(r.diagonal_moves, 0);
    assert_int_equal(r.straight_moves, 2);
    assert_int_equal(r.cost, 2 * kStraightCost);
    // kInflated blocks like kLethal.
    CostGrid k(3, 3, 0.01);
    k.set(1, 0, kInflated);
    const PlanResult rk = planner.Plan(k, {0, 0}, {2, 1}, opt);
    assert_true(rk.ok());
    for (Cell c : rk.cells) assert_false(c == (Cell{1, 0}));
    assert_string_equal(PathFault(k, rk, {0, 0}, {2, 1}, true), "");
  }
}

// At weight 1 the octile heuristic never exceeds the true cost to the goal
// (reverse Dijkstra from the goal, with and without cell costs).
void test_heuristic_admissible(void** state) {
  (void)state;
  std::mt19937 rng(3);
  for (int n = 0; n < 40; ++n) {
    const CostGrid g = RandomGrid(rng, 30, 25, 0.3, n % 2 == 1);
    const Cell t = RandomFreeCell(rng, g);
    const auto to_goal = DijkstraAll(g, t, n % 2 == 1, true);
    for (int y = 0; y < g.height(); ++y) {
      for (int x = 0; x < g.width(); ++x) {
        const uint64_t d = to_goal[y * g.width() + x];
        if (d == UINT64_MAX) continue;
        if (OctileDistance({x, y}, t) > d) {
          fail_msg("grid %d: h(%d,%d) = %llu > cost %llu", n, x, y,
                   static_cast<unsigned long long>(OctileDistance({x, y}, t)),
                   static_cast<unsigned long long>(d));
        }
      }
    }
  }
  // And it is exact in free space.
  CostGrid open(50, 50, 0.01);
  const auto d = DijkstraAll(open, {3, 4}, false, true);
  assert_int_equal(d[40 * 50 + 17], OctileDistance({17, 40}, {3, 4}));
}

// Weight 10: a valid path, at most 10x the optimum, fewer expansions on an
// open-ish grid.
void test_weighted(void** state) {
  (void)state;
  std::mt19937 rng(5);
  AStar planner;
  size_t exp1 = 0, exp10 = 0;
  for (int n = 0; n < 50; ++n) {
    const CostGrid g = RandomGrid(rng, 80, 80, 0.2, n % 2 == 1);
    const Cell s{0, 0}, t{79, 79};
    if (g.Blocked(s) || g.Blocked(t)) continue;
    for (const bool jump : {false, true}) {
      AStarOptions o1, o10;
      o1.jump_points = o10.jump_points = jump;
      o10.heuristic_weight = 10;
      const PlanResult r1 = planner.Plan(g, s, t, o1);
      const PlanResult r10 = planner.Plan(g, s, t, o10);
      assert_int_equal(r1.ok(), r10.ok());
      if (!r1.ok()) continue;
      assert_string_equal(PathFault(g, r10, s, t, true), "");
      assert_true(r10.cost >= r1.cost);
      assert_true(r10.cost <= 10 * r1.cost);
      exp1 += r1.expanded;
      exp10 += r10.expanded;
    }
  }
  assert_true(exp10 < exp1);
}

void test_statuses(void** state) {
  (void)state;
  AStar planner;
  CostGrid g(10, 6, 0.01);
  g.set(2, 2, kLethal);
  g.set(3, 3, kInflated);
  auto status = [&](Cell s, Cell t) { return static_cast<int>(planner.Plan(g, s, t).status); };
  assert_int_equal(status({-1, 0}, {5, 5}), static_cast<int>(PlanStatus::kStartOutside));
  assert_int_equal(status({0, 6}, {5, 5}), static_cast<int>(PlanStatus::kStartOutside));
  assert_int_equal(status({0, 0}, {10, 5}), static_cast<int>(PlanStatus::kGoalOutside));
  assert_int_equal(status({2, 2}, {5, 5}), static_cast<int>(PlanStatus::kStartBlocked));
  assert_int_equal(status({3, 3}, {5, 5}), static_cast<int>(PlanStatus::kStartBlocked));
  assert_int_equal(status({0, 0}, {2, 2}), static_cast<int>(PlanStatus::kGoalBlocked));
  assert_int_equal(status({0, 0}, {3, 3}), static_cast<int>(PlanStatus::kGoalBlocked));
  // A wall splits the grid: unreachable, from either side, either search.
  for (int y = 0; y < 6; ++y) g.set(6, y, kLethal);
  for (const Search& search : kSearches) {
    const PlanResult r = planner.Plan(g, {0, 0}, {9, 5}, OptionsFor(search));
    assert_int_equal(static_cast<int>(r.status), static_cast<int>(PlanStatus::kUnreachable));
    assert_true(r.cells.empty());
    assert_true(r.expanded > 0);
  }
  // Start == goal: one cell, cost 0.
  for (const Search& search : kSearches) {
    const PlanResult same = planner.Plan(g, {1, 1}, {1, 1}, OptionsFor(search));
    assert_true(same.ok());
    assert_int_equal(same.cells.size(), 1);
    assert_int_equal(same.cost, 0);
  }
  // Too large.
  CostGrid big(2049, 1025, 0.01);
  assert_int_equal(static_cast<int>(planner.Plan(big, {0, 0}, {1, 1}).status),
                   static_cast<int>(PlanStatus::kGridTooLarge));
}

// Thousands of queries on one planner run through every stamp wrap (A*
// 4095 generations, jump search 255) and still match a fresh planner.
void test_repeated_queries_reuse_memory(void** state) {
  (void)state;
  std::mt19937 rng(11);
  const CostGrid g = RandomGrid(rng, 40, 30, 0.25, false);
  AStar reused;
  for (int q = 0; q < 4500; ++q) {
    const Cell s = RandomFreeCell(rng, g), t = RandomFreeCell(rng, g);
    const AStarOptions opt = OptionsFor(kSearches[q % 4]);
    const PlanResult a = reused.Plan(g, s, t, opt);
    if (q % 97 == 0 || q > 4080) {
      AStar fresh;
      const PlanResult b = fresh.Plan(g, s, t, opt);
      assert_int_equal(static_cast<int>(a.status), static_cast<int>(b.status));
      assert_int_equal(a.cost, b.cost);
      assert_int_equal(a.expanded, b.expanded);
    }
  }
  // A grid of another size reallocates and still works.
  const CostGrid g2 = RandomGrid(rng, 17, 9, 0.0, false);
  const PlanResult r = reused.Plan(g2, {0, 0}, {16, 8});
  assert_true(r.ok());
  assert_int_equal(r.cost, OctileDistance({0, 0}, {16, 8}));
}

// kDiagonalCost / kStraightCost approximates sqrt(2) to 1e-13 and the
// reported length is exact octile geometry.
void test_cost_constants(void** state) {
  (void)state;
  const double ratio = static_cast<double>(kDiagonalCost) / static_cast<double>(kStraightCost);
  assert_true(std::fabs(ratio - std::sqrt(2.0)) < 1e-13);
  // 10/14 misorders: 5 diagonals (70) tie 7 straights (70), yet 5 sqrt(2) > 7.
  assert_true(5 * kDiagonalCost > 7 * kStraightCost);
  // 1000/1414 misorders 985 diagonals against 1393 straights (1393000 vs
  // 1392790 says the diagonals are shorter; they are longer: 1393.0003).
  assert_true(985 * kDiagonalCost > 1393 * kStraightCost);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_optimal_vs_dijkstra_uniform),
      cmocka_unit_test(test_optimal_vs_dijkstra_structured),
      cmocka_unit_test(test_optimal_long_detours),
      cmocka_unit_test(test_optimal_vs_dijkstra_with_costs),
      cmocka_unit_test(test_true_octile_length),
      cmocka_unit_test(test_no_corner_cutting),
      cmocka_unit_test(test_heuristic_admissible),
      cmocka_unit_test(test_weighted),
      cmocka_unit_test(test_statuses),
      cmocka_unit_test(test_repeated_queries_reuse_memory),
      cmocka_unit_test(test_cost_constants),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
