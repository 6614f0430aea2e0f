// Visiting order: Held-Karp equals brute force over all orders for up to 8
// food sources, symmetric or not, with unreachable pairs; the heuristic
// beyond kMaxExactSites returns a valid order; the A* cost matrix.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "khep/planning/tour.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::planning;

CostMatrix RandomMatrix(std::mt19937& rng, int n_sites, bool symmetric, double p_no_path) {
  std::uniform_real_distribution<double> u(0, 1);
  CostMatrix m(n_sites + 1, std::vector<double>(n_sites + 1, 0));
  // Points in the plane (metric) plus noise, so orders genuinely differ.
  std::vector<double> x(n_sites + 1), y(n_sites + 1);
  for (int i = 0; i <= n_sites; ++i) {
    x[i] = u(rng);
    y[i] = u(rng);
  }
  for (int i = 0; i <= n_sites; ++i) {
    for (int j = 0; j <= n_sites; ++j) {
      if (i == j) continue;
      if (symmetric && j < i) {
        m[i][j] = m[j][i];
        continue;
      }
      m[i][j] = std::hypot(x[i] - x[j], y[i] - y[j]) * (1 + 0.3 * u(rng));
      if (u(rng) < p_no_path) m[i][j] = kNoPath;
    }
  }
  return m;
}

double BruteForce(const CostMatrix& m) {
  std::vector<int> order(m.size() - 1);
  std::iota(order.begin(), order.end(), 1);
  double best = kNoPath;
  do {
    best = std::min(best, TourCost(m, order));
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

void test_held_karp_equals_brute_force(void** state) {
  (void)state;
  std::mt19937 rng(2016);
  for (int n_sites = 1; n_sites <= 8; ++n_sites) {
    for (int trial = 0; trial < (n_sites <= 6 ? 60 : 15); ++trial) {
      const bool symmetric = trial % 2 == 0;
      const CostMatrix m = RandomMatrix(rng, n_sites, symmetric, trial % 5 == 4 ? 0.2 : 0.0);
      const Tour t = OptimalTour(m);
      const double want = BruteForce(m);
      assert_true(t.exact);
      assert_int_equal(t.order.size(), n_sites);
      std::vector<int> sorted = t.order;
      std::sort(sorted.begin(), sorted.end());
      for (int i = 0; i < n_sites; ++i) assert_int_equal(sorted[i], i + 1);
      if (want == kNoPath) {
        assert_true(t.cost == kNoPath);
        continue;
      }
      if (std::fabs(t.cost - want) > 1e-12 || std::fabs(TourCost(m, t.order) - t.cost) > 1e-12) {
        fail_msg("%d sites trial %d: Held-Karp %.15f, brute force %.15f", n_sites, trial, t.cost,
                 want);
      }
    }
  }
}

void test_degenerate_inputs(void** state) {
  (void)state;
  assert_true(OptimalTour({}).order.empty());
  const Tour nest_only = OptimalTour({{0}});
  assert_true(nest_only.order.empty());
  assert_true(nest_only.cost == 0);
  assert_true(OptimalTour({{0, 1}, {1}}).order.empty());  // not square
  // A one-way street: the only finite tour is 0 -> 2 -> 1 -> 0.
  const CostMatrix oneway{{0, kNoPath, 1}, {1, 0, kNoPath}, {kNoPath, 1, 0}};
  const Tour t = OptimalTour(oneway);
  assert_int_equal(t.order.size(), 2);
  assert_int_equal(t.order[0], 2);
  assert_int_equal(t.order[1], 1);
  assert_true(t.cost == 3);
}

void test_heuristic_beyond_exact_limit(void** state) {
  (void)state;
  std::mt19937 rng(17);
  const CostMatrix m = RandomMatrix(rng, kMaxExactSites + 4, true, 0);
  const Tour t = OptimalTour(m);
  assert_false(t.exact);
  std::vector<int> sorted = t.order;
  std::sort(sorted.begin(), sorted.end());
  for (int i = 0; i < kMaxExactSites + 4; ++i) assert_int_equal(sorted[i], i + 1);
  assert_true(std::fabs(TourCost(m, t.order) - t.cost) < 1e-12);
  // 2-opt leaves no improving reversal.
  for (size_t i = 0; i + 1 < t.order.size(); ++i) {
    for (size_t j = i + 1; j < t.order.size(); ++j) {
      std::vector<int> c = t.order;
      std::reverse(c.begin() + i, c.begin() + j + 1);
      assert_true(TourCost(m, c) >= t.cost - 1e-12);
    }
  }
}

void test_path_cost_matrix(void** state) {
  (void)state;
  CostGrid g(30, 20, 0.01);
  for (int y = 0; y < 15; ++y) g.set(10, y, kLethal);  // a wall with a gap at the top
  g.set(25, 10, kLethal);
  AStar planner;
  const std::vector<Cell> sites{{2, 2}, {20, 2}, {25, 10}, {5, 18}};
  const CostMatrix m = PathCostMatrix(planner, g, sites);
  assert_int_equal(m.size(), 4);
  assert_true(m[0][0] == 0);
  assert_true(m[0][2] == kNoPath && m[2][0] == kNoPath);  // a blocked site
  const double direct = std::hypot(18, 0) * 0.01;
  assert_true(m[0][1] > direct + 0.05);                                       // around the wall
  assert_true(std::fabs(m[0][1] - m[1][0]) < 1e-12);                          // symmetric here
  assert_true(std::fabs(m[0][3] - 0.01 * (3 * std::sqrt(2.0) + 13)) < 1e-9);  // open octile
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_held_karp_equals_brute_force),
      cmocka_unit_test(test_degenerate_inputs),
      cmocka_unit_test(test_heuristic_beyond_exact_limit),
      cmocka_unit_test(test_path_cost_matrix),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
