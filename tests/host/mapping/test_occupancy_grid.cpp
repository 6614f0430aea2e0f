// host/mapping occupancy grid: unbounded tiles, table updates with clamping,
// ray integration, copy-on-write, map image conversion, the IR inverse
// sensor model and the IR response curve.
#include <cmath>
#include <cstdlib>
#include <vector>

#include "khep/mapping/ir_inverse_model.hpp"
#include "khep/mapping/ir_response.hpp"
#include "khep/mapping/occupancy_grid.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::mapping::CellIndex;
using khep::mapping::kLogOddsUnknown;
using khep::mapping::OccupancyGrid;

void test_unknown_until_touched_and_unbounded(void** state) {
  (void)state;
  OccupancyGrid g(5000);
  assert_int_equal(g.tile_count(), 0);
  assert_int_equal(g.Get({0, 0}), kLogOddsUnknown);
  assert_int_equal(g.tile_count(), 0);  // reading never allocates
  assert_true(g.KnownBounds().empty());
  // Far apart in every direction, including negative indices.
  g.ApplyHit({-1000000, 5});
  g.ApplyMiss({1000000, -7});
  g.ApplyMiss({-1, -1});
  assert_int_equal(g.tile_count(), 3);
  assert_int_equal(g.Get({-1000000, 5}), g.l_hit());
  assert_int_equal(g.Get({1000000, -7}), g.l_miss());
  assert_int_equal(g.Get({-1, -1}), g.l_miss());
  assert_int_equal(g.Get({-1, 0}), kLogOddsUnknown);  // a tile never touched
  const auto b = g.KnownBounds();
  assert_int_equal(b.min_x, -1000000);
  assert_int_equal(b.max_x, 1000000);
  assert_int_equal(b.min_y, -7);
  assert_int_equal(b.max_y, 5);
  // CellAt is a floor division from the origin.
  OccupancyGrid h(5000, -12000, 3000);
  assert_int_equal(h.CellAt(-12000, 3000).x, 0);
  assert_int_equal(h.CellAt(-12001, 3000).x, -1);
  assert_int_equal(h.CellAt(-7001, 2999).x, 0);
  assert_int_equal(h.CellAt(-7001, 2999).y, -1);
  assert_int_equal(h.CellAt(-7000, 8000).x, 1);
  assert_int_equal(h.CellAt(-7000, 8000).y, 1);
}

void test_table_updates_clamp(void** state) {
  (void)state;
  OccupancyGrid g(10000);
  // OctoMap defaults: logit(0.7) = 0.847, logit(0.4) = -0.405,
  // logit(0.97) = 3.476, logit(0.12) = -1.992 nats, 1024 units per nat.
  assert_int_equal(g.l_hit(), 868);
  assert_int_equal(g.l_miss(), -415);
  assert_int_equal(g.l_max(), 3560);
  assert_int_equal(g.l_min(), -2040);
  const CellIndex c{3, 4};
  for (int i = 1; i <= 4; i++) {
    g.ApplyHit(c);
    assert_int_equal(g.Get(c), i * 868);
  }
  g.ApplyHit(c);
  assert_int_equal(g.Get(c), 3560);  // 5 * 868 = 4340 clamped
  g.ApplyMiss(c);
  assert_int_equal(g.Get(c), 3560 - 415);
  for (int i = 0; i < 20; i++) g.ApplyMiss(c);
  assert_int_equal(g.Get(c), -2040);
  g.Set(c, 30000);
  assert_int_equal(g.Get(c), 3560);  // Set clamps too
  assert_true(std::fabs(khep::mapping::ProbabilityFromLogOdds(868) - 0.7) < 1e-3);
}

void test_ray_cells_and_ends(void** state) {
  (void)state;
  OccupancyGrid g(10000);
  const int n = g.IntegrateRay({-3, 2}, {7, -2}, true);
  assert_int_equal(n, 11);  // max(|dx|, |dy|) + 1 cells, each once
  assert_int_equal(g.Get({-3, 2}), g.l_miss());
  assert_int_equal(g.Get({7, -2}), g.l_hit());
  int misses = 0;
  for (int x = -3; x <= 7; x++)
    for (int y = -2; y <= 2; y++)
      if (g.Get({x, y}) == g.l_miss()) misses++;
  assert_int_equal(misses, 10);
  // One cell per column: the line is x-major.
  for (int x = -3; x <= 6; x++) {
    int in_col = 0;
    for (int y = -2; y <= 2; y++) in_col += g.Get({x, y}) != kLogOddsUnknown;
    assert_int_equal(in_col, 1);
  }
  // A ray across tile borders, steep and reversed; no hit at the end.
  OccupancyGrid h(10000);
  assert_int_equal(h.IntegrateRay({70, 200}, {60, -100}, false), 301);
  assert_int_equal(h.Get({60, -100}), h.l_miss());
  assert_int_equal(h.Get({70, 200}), h.l_miss());
  // A single-cell ray is just its end.
  assert_int_equal(h.IntegrateRay({5, 5}, {5, 5}, true), 1);
  assert_int_equal(h.Get({5, 5}), h.l_hit());
}

void test_copy_on_write(void** state) {
  (void)state;
  OccupancyGrid a(5000);
  a.IntegrateRay({0, 0}, {100, 0}, true);
  OccupancyGrid b = a;  // shares tiles
  b.ApplyHit({10, 0});
  a.ApplyHit({20, 0});  // a's cached tile must not leak into b
  assert_int_equal(a.Get({10, 0}), a.l_miss());
  assert_int_equal(b.Get({10, 0}), a.l_miss() + a.l_hit());
  assert_int_equal(b.Get({20, 0}), a.l_miss());
  assert_int_equal(a.Get({20, 0}), a.l_miss() + a.l_hit());
  assert_int_equal(a.Get({100, 0}), a.l_hit());
  assert_int_equal(b.Get({100, 0}), a.l_hit());
}

void test_map_image_round_trip(void** state) {
  (void)state;
  OccupancyGrid g(5000, 1000, -2000);
  g.IntegrateRay({0, 0}, {9, 0}, true);
  g.IntegrateRay({0, 3}, {4, 3}, false);
  g.Set({2, 1}, 0);  // observed, p = 0.5: unknown in a trinary image
  const khep::mapping::MapImage m = g.ToMapImage({});
  assert_int_equal(m.width, 10);
  assert_int_equal(m.height, 4);
  assert_true(std::fabs(m.origin_x_m - 0.001) < 1e-12);
  assert_true(std::fabs(m.origin_y_m + 0.002) < 1e-12);
  assert_int_equal(m.at(0, 0), 255);  // one miss: p = 0.4, between the thresholds
  assert_int_equal(m.at(9, 0), 100);  // p = 0.7 > 0.65
  assert_int_equal(m.at(2, 1), 255);
  assert_int_equal(m.at(5, 2), 255);  // never observed
  OccupancyGrid::ImageOptions prob;
  prob.probability_scale = true;
  const khep::mapping::MapImage pm = g.ToMapImage(prob);
  assert_int_equal(pm.at(0, 0), 40);
  assert_int_equal(pm.at(9, 0), 70);
  assert_int_equal(pm.at(2, 1), 50);
  assert_int_equal(pm.at(5, 2), 255);
  // Back into a grid: occupied -> l_max, free -> l_min, unknown stays unknown.
  const OccupancyGrid back = OccupancyGrid::FromMapImage(m);
  assert_int_equal(back.resolution_um(), 5000);
  assert_int_equal(back.origin_x_um(), 1000);
  assert_int_equal(back.origin_y_um(), -2000);
  assert_int_equal(back.Get({9, 0}), back.l_max());
  assert_int_equal(back.Get({0, 0}), kLogOddsUnknown);
  const khep::mapping::MapImage again = back.ToMapImage({}, {0, 0, 9, 3});
  assert_true(again.cells == m.cells);
  // A rotated map is refused.
  khep::mapping::MapImage rot = m;
  rot.origin_yaw_rad = 0.1;
  bool threw = false;
  try {
    OccupancyGrid::FromMapImage(rot);
  } catch (const khep::mapping::MapError&) {
    threw = true;
  }
  assert_true(threw);
}

// The sensor sits at a cell centre looking along +x; cells 5 mm.
void test_ir_inverse_model_hit(void** state) {
  (void)state;
  OccupancyGrid g(5000);
  khep::PoseFx s{102500, 102500, 0};
  const khep::mapping::IrInverseParams p;
  const int n = khep::mapping::IntegrateIrReading(&g, s, 30000, p);
  assert_true(n > 6);
  const CellIndex at = g.CellAt(s.x_um, s.y_um);
  assert_int_equal(g.Get(at), g.l_miss());  // the sensor's own cell
  for (int k = 1; k <= 5; k++) assert_int_equal(g.Get({at.x + k, at.y}), g.l_miss());
  assert_int_equal(g.Get({at.x + 6, at.y}), g.l_hit());        // 30 mm: the hit band
  assert_int_equal(g.Get({at.x + 7, at.y}), kLogOddsUnknown);  // nothing beyond
  assert_int_equal(g.Get({at.x - 2, at.y}), kLogOddsUnknown);  // behind
  // 25 mm at 31 deg off axis: outside the 12.5 deg cone.
  assert_int_equal(g.Get({at.x + 4, at.y + 3}), kLogOddsUnknown);
  // 20.6 mm at 14 deg: outside the cone; 25.5 mm at 11.3 deg: inside, free;
  // 40.3 mm: beyond the hit band.
  assert_int_equal(g.Get({at.x + 4, at.y + 1}), kLogOddsUnknown);
  assert_int_equal(g.Get({at.x + 5, at.y + 1}), g.l_miss());
  assert_int_equal(g.Get({at.x + 8, at.y + 1}), kLogOddsUnknown);
  OccupancyGrid h(5000);
  khep::mapping::IntegrateIrReading(&h, s, 40000, p);
  assert_int_equal(h.Get({at.x + 4, at.y}), h.l_miss());
  // 40.3 mm at 7.1 deg: the hit arc is only +-5 deg wide.
  assert_int_equal(h.Get({at.x + 8, at.y + 1}), kLogOddsUnknown);
  assert_int_equal(h.Get({at.x + 8, at.y}), h.l_hit());
}

void test_ir_inverse_model_nothing(void** state) {
  (void)state;
  khep::mapping::IrInverseParams p;
  p.reliable_range_um = 40000;
  p.max_range_um = 60000;
  for (int32_t reading : {-1, 70000}) {  // nothing, and a hit beyond max range
    OccupancyGrid g(5000);
    khep::PoseFx s{102500, 102500, 0x40000000u};  // looking along +y
    khep::mapping::IntegrateIrReading(&g, s, reading, p);
    const CellIndex at = g.CellAt(s.x_um, s.y_um);
    for (int k = 0; k <= 7; k++) assert_int_equal(g.Get({at.x, at.y + k}), g.l_miss());
    assert_int_equal(g.Get({at.x, at.y + 8}), kLogOddsUnknown);  // 40 mm: not < reliable
    assert_int_equal(g.Get({at.x, at.y + 10}), kLogOddsUnknown);
    for (int x = at.x - 10; x <= at.x + 10; x++)
      for (int y = at.y - 10; y <= at.y + 10; y++)
        assert_true(g.Get({x, y}) == kLogOddsUnknown || g.Get({x, y}) == g.l_miss());
  }
}

void test_ir_response_curve(void** state) {
  (void)state;
  const khep::mapping::IrResponse c;
  assert_int_equal(c.RawAt(10000), 1000);
  assert_int_equal(c.RawAt(20000), 450);
  assert_int_equal(c.RawAt(60000), 125);
  assert_int_equal(c.RawAt(25000), 362);  // 450 - 87.5, the step rounded away from 0
  assert_int_equal(c.RawAt(1000), 1023);  // saturated near
  assert_int_equal(c.RawAt(500000), 80);  // floor far
  assert_int_equal(c.DistanceAt(275), 30000);
  assert_int_equal(c.DistanceAt(1023), 8000);
  assert_int_equal(c.DistanceAt(2000), 8000);
  assert_int_equal(c.DistanceAt(10), 100000);
  assert_int_equal(c.DistanceAt(170), 45000);  // halfway 190 -> 150
  // Raw -> distance -> raw returns the value on the curve's monotone part.
  for (int raw = 81; raw <= 1023; raw++) assert_int_equal(c.RawAt(c.DistanceAt(raw)), raw);
  // Slope: 20 -> 30 mm falls 175 raw, i.e. 17500 raw per metre.
  assert_int_equal(c.SlopeRawPerM(25000), 17500);
  assert_int_equal(c.SlopeRawPerM(30000), (17500 + 8500) / 2);
  bool threw = false;
  try {
    khep::mapping::IrResponse bad({{10000, 100}, {5000, 50}});
  } catch (const std::invalid_argument&) {
    threw = true;
  }
  assert_true(threw);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_unknown_until_touched_and_unbounded),
      cmocka_unit_test(test_table_updates_clamp),
      cmocka_unit_test(test_ray_cells_and_ends),
      cmocka_unit_test(test_copy_on_write),
      cmocka_unit_test(test_map_image_round_trip),
      cmocka_unit_test(test_ir_inverse_model_hit),
      cmocka_unit_test(test_ir_inverse_model_nothing),
      cmocka_unit_test(test_ir_response_curve),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
