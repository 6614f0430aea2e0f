// task/round_order: the open round walk (start -> every site -> nest) from
// planning's closed Held-Karp tour, against brute force over permutations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

#include "khep/task/round_order.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep::task;
namespace planning = khep::planning;

double WalkCost(const std::vector<double>& from, const std::vector<double>& to,
                const planning::CostMatrix& between, const std::vector<int>& order) {
  double c = from[static_cast<size_t>(order.front())];
  for (size_t k = 1; k < order.size(); ++k) {
    c += between[static_cast<size_t>(order[k - 1])][static_cast<size_t>(order[k])];
  }
  return c + to[static_cast<size_t>(order.back())];
}

// Random asymmetric costs, 1..8 sites: the order's cost equals the brute-force
// minimum, the order is a permutation, and its reported cost is its cost.
void test_matches_brute_force(void** state) {
  (void)state;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.05, 2.0);
  int checked = 0;
  for (int n = 1; n <= 8; ++n) {
    for (int trial = 0; trial < (n <= 6 ? 40 : 6); ++trial) {
      std::vector<double> from(n), to(n);
      planning::CostMatrix between(n, std::vector<double>(n, 0));
      for (int i = 0; i < n; ++i) {
        from[i] = u(rng);
        to[i] = u(rng);
        for (int j = 0; j < n; ++j) between[i][j] = i == j ? 0 : u(rng);
      }
      const RoundOrder r = PlanRoundOrder(from, to, between);
      std::vector<int> perm(n);
      std::iota(perm.begin(), perm.end(), 0);
      double best = 1e18;
      do {
        best = std::min(best, WalkCost(from, to, between, perm));
      } while (std::next_permutation(perm.begin(), perm.end()));
      assert_true(r.exact);
      assert_int_equal(r.order.size(), static_cast<size_t>(n));
      std::vector<int> sorted = r.order;
      std::sort(sorted.begin(), sorted.end());
      for (int i = 0; i < n; ++i) assert_int_equal(sorted[i], i);
      assert_true(std::fabs(WalkCost(from, to, between, r.order) - r.cost) < 1e-9);
      assert_true(std::fabs(r.cost - best) < 1e-9);
      ++checked;
    }
  }
  std::printf("round order: %d random instances (1..8 sites) equal brute force\n", checked);
}

// On a line, start at 0, sites at 1, 3, 2, nest at 4: visit in x order.
void test_open_walk_on_a_line(void** state) {
  (void)state;
  const std::vector<double> xs = {1, 3, 2};
  std::vector<double> from, to;
  planning::CostMatrix between(3, std::vector<double>(3, 0));
  for (size_t i = 0; i < 3; ++i) {
    from.push_back(xs[i]);
    to.push_back(4 - xs[i]);
    for (size_t j = 0; j < 3; ++j) between[i][j] = std::fabs(xs[i] - xs[j]);
  }
  const RoundOrder r = PlanRoundOrder(from, to, between);
  assert_int_equal(r.order.size(), 3);
  assert_int_equal(r.order[0], 0);
  assert_int_equal(r.order[1], 2);
  assert_int_equal(r.order[2], 1);
  assert_true(std::fabs(r.cost - 4) < 1e-12);
}

void test_degenerate_inputs(void** state) {
  (void)state;
  const RoundOrder none = PlanRoundOrder({}, {}, {});
  assert_true(none.order.empty() && none.cost == 0);
  const RoundOrder bad = PlanRoundOrder({1, 2}, {1}, {{0, 1}, {1, 0}});
  assert_true(bad.order.empty() && bad.cost == planning::kNoPath);
  // Unreachable pairs force the only finite order.
  const double X = planning::kNoPath;
  const RoundOrder forced = PlanRoundOrder({1, X}, {X, 1}, {{0, 1}, {X, 0}});
  assert_int_equal(forced.order[0], 0);
  assert_int_equal(forced.order[1], 1);
  assert_true(std::fabs(forced.cost - 3) < 1e-12);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_matches_brute_force),
      cmocka_unit_test(test_open_walk_on_a_line),
      cmocka_unit_test(test_degenerate_inputs),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
