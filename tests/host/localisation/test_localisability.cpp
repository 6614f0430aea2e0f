// host/localisation localisability layer: cells worked out by hand on small
// hand-made maps (one straight wall, a corner, open floor), first with four
// beams from the robot's centre (0, 90, 180, 270 deg) and single-ray
// tables, so each count and each direction follows from the geometry;
// then the Khepera's eight sensors with the filter's 5-ray cone.
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/localisability.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using khep::mapping::CellMap;
using khep::mapping::IrResponse;
using Summary = loc::Localisability::Summary;
constexpr int32_t kFree = loc::Localisability::kUnconstrained;

// 0.6 x 0.6 m at 10 mm with nothing in it; walls are added per test.
CellMap Floor() {
  CellMap m;
  m.width = m.height = 60;
  m.resolution_um = 10000;
  m.cells.assign(60 * 60, 0);
  return m;
}
// Cells y < 20 mm occupied: a straight wall along x.
void BottomWall(CellMap* m) {
  for (int y = 0; y < 2; y++)
    for (int x = 0; x < 60; x++) m->cells[static_cast<size_t>(y) * 60 + x] = 100;
}
void LeftWall(CellMap* m) {
  for (int y = 0; y < 60; y++)
    for (int x = 0; x < 2; x++) m->cells[static_cast<size_t>(y) * 60 + x] = 100;
}

// Four beams from the centre, 90 deg apart.
loc::IrBeamParams CrossBeams() {
  loc::IrBeamParams p;
  p.sensors.clear();
  for (int d = 0; d < 4; d++) p.sensors.push_back({0, 0, loc::Angle32FromMdeg(d * 90000)});
  return p;
}

struct Layer {
  CellMap map;
  IrResponse curve;
  loc::BeamMap beams;
  loc::IrBeamModel model;
  loc::Localisability layer;
  Layer(const CellMap& m, const loc::IrBeamParams& ir, const loc::BeamMapParams& bp)
      : map(m),
        beams(map, bp, &curve),
        model(&beams, curve, ir),
        layer(beams, model, loc::LocalisabilityParams{}) {}
};

// The model's range sigma at 30 mm: a beam square to a wall 30 mm away
// constrains the distance to it by exactly this.
int32_t Sigma30(const Layer& l) { return l.model.SigmaUm(l.model.ExpectedBin(30000)); }

void assert_near_pct(int64_t got, int64_t want, int pct) {
  if (std::llabs(got - want) * 100 > want * pct)
    fail_msg("got %lld, want %lld +-%d %%", static_cast<long long>(got),
             static_cast<long long>(want), pct);
}

void test_grid_shape(void** state) {
  (void)state;
  CellMap m = Floor();
  BottomWall(&m);
  const Layer l(m, CrossBeams(), {});
  // 600 mm in 20 mm cells, 16 headings 22.5 deg apart.
  assert_int_equal(l.layer.width(), 30);
  assert_int_equal(l.layer.height(), 30);
  assert_int_equal(l.layer.headings(), 16);
  int32_t ix = -1, iy = -1;
  assert_true(l.layer.CellOf(310000, 50000, &ix, &iy));
  assert_int_equal(ix, 15);
  assert_int_equal(iy, 2);
  assert_false(l.layer.CellOf(-1, 50000, &ix, &iy));
  // Inside the wall, and within 25 mm of it: not free space for the robot.
  assert_false(l.layer.AtCell(15, 0).free);
  assert_false(l.layer.AtCell(15, 1).free);  // centre 30 mm: 10 mm off the wall
  assert_true(l.layer.AtCell(15, 2).free);
}

// Cell (15, 2): centre (310, 50) mm, 30 mm above the wall's face at 20 mm.
void test_straight_wall_by_hand(void** state) {
  (void)state;
  CellMap m = Floor();
  BottomWall(&m);
  const Layer l(m, CrossBeams(), {});
  const int32_t sigma = Sigma30(l);
  // Heading 0 (bin 0): only the beam at 270 deg sees the wall, square to
  // it at 30 mm; the 0 and 180 deg beams run along it, the 90 deg beam
  // sees nothing within 60 mm. Its range changes with y only (d r / d y =
  // 1), so y is known to sigma(30 mm) and x not at all: the weakest
  // direction is along the wall. Turning the robot lengthens the beam by
  // 1 / cos either way, so to first order it says nothing of the heading.
  Summary s = l.layer.AtHeading(15, 2, 0);
  assert_int_equal(s.beams, 1);
  assert_int_equal(s.weak_sd_um, kFree);
  assert_near_pct(s.strong_sd_um, sigma, 2);
  assert_int_equal(s.weak_x_q14, 1 << 14);
  assert_int_equal(s.weak_y_q14, 0);
  assert_true(s.heading_sd_urad > 1000000);
  // Heading 22.5 deg (bin 1): the beam at 292.5 deg reads 30 / cos 22.5 =
  // 32.5 mm; the one at 202.5 deg would need 30 / sin 22.5 = 78 mm, out of
  // range. One beam.
  assert_int_equal(l.layer.AtHeading(15, 2, 1).beams, 1);
  // Heading 45 deg (bin 2): beams at 225 and 315 deg, each 42.4 mm. Two.
  s = l.layer.AtHeading(15, 2, 2);
  assert_int_equal(s.beams, 2);
  // Both oblique beams still only measure the distance to the wall: y
  // alone, now with gradient 1 / cos 45 each (more information per beam
  // than a square one would have at 42 mm, less than at 30 mm).
  assert_int_equal(s.weak_sd_um, kFree);
  assert_int_equal(s.weak_y_q14, 0);
  // Heading-free: the best count is 2, and every heading measures y only.
  s = l.layer.AtCell(15, 2);
  assert_int_equal(s.beams, 2);
  assert_int_equal(s.weak_sd_um, kFree);
  assert_int_equal(s.weak_x_q14, 1 << 14);
  assert_true(s.strong_sd_um < 3 * sigma);
}

// The corner of the bottom and left walls; cell (2, 2), centre (50, 50) mm,
// 30 mm from each face.
void test_corner_by_hand(void** state) {
  (void)state;
  CellMap m = Floor();
  BottomWall(&m);
  LeftWall(&m);
  const Layer l(m, CrossBeams(), {});
  const int32_t sigma = Sigma30(l);
  // Heading 0: the 180 deg beam measures x, the 270 deg beam y, each square
  // to its wall at 30 mm: both directions known to sigma(30 mm).
  Summary s = l.layer.AtHeading(2, 2, 0);
  assert_int_equal(s.beams, 2);
  assert_near_pct(s.weak_sd_um, sigma, 2);
  assert_near_pct(s.strong_sd_um, sigma, 2);
  // Heading-free: still both constrained.
  s = l.layer.AtCell(2, 2);
  assert_true(s.beams >= 2);
  assert_true(s.weak_sd_um != kFree);
  assert_true(s.weak_sd_um < 3 * sigma);
  // Along the bottom wall, far from the corner (cell (15, 2)), only y.
  assert_int_equal(l.layer.AtCell(15, 2).weak_sd_um, kFree);
}

// Cell (15, 15), centre (310, 310) mm: every wall is more than 60 mm away.
void test_open_floor_by_hand(void** state) {
  (void)state;
  CellMap m = Floor();
  BottomWall(&m);
  LeftWall(&m);
  const Layer l(m, CrossBeams(), {});
  for (int k = 0; k < l.layer.headings(); k++) {
    const Summary s = l.layer.AtHeading(15, 15, k);
    assert_int_equal(s.beams, 0);
    assert_int_equal(s.weak_sd_um, kFree);
    assert_int_equal(s.strong_sd_um, kFree);
    assert_int_equal(s.heading_sd_urad, kFree);
  }
  const Summary s = l.layer.AtCell(15, 15);
  assert_true(s.free);
  assert_int_equal(s.beams, 0);
  // 70 mm from the bottom wall (cell (15, 4), centre y = 90 mm): the beam at
  // 270 deg reads 70 mm, beyond the usable 60 mm. Nothing.
  assert_int_equal(l.layer.AtCell(15, 4).beams, 0);
}

// The Khepera's eight sensors and the filter's cone table along the
// straight wall: several beams see it, the weakest direction is along it
// and the strongest across; nothing on open floor.
void test_khepera_sensors_along_a_wall(void** state) {
  (void)state;
  CellMap m = Floor();
  BottomWall(&m);
  const loc::LocaliserConfig c;
  const Layer l(m, c.ir, c.beam_map);
  const Summary s = l.layer.AtCell(15, 2);
  assert_true(s.beams >= 3);
  assert_true(s.weak_x_q14 > 16000);  // within 12 deg of the wall's direction
  assert_true(s.strong_sd_um < 5000);
  assert_true(s.weak_sd_um == kFree || s.weak_sd_um > 10 * s.strong_sd_um);
  assert_int_equal(l.layer.AtCell(15, 15).beams, 0);
  // Facing the wall (heading 270 deg, bin 12) the front sensors see it and
  // a turn changes their ranges unevenly: the heading is constrained.
  assert_true(l.layer.AtHeading(15, 2, 12).beams >= 2);
}

void test_rejects_bad_parameters(void** state) {
  (void)state;
  const CellMap m = Floor();
  const IrResponse curve;
  const loc::BeamMap bm(m);
  const loc::IrBeamModel model(&bm, curve, loc::IrBeamParams{});
  auto rejects = [&](const loc::LocalisabilityParams& p) {
    try {
      loc::Localisability l(bm, model, p);
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  loc::LocalisabilityParams p;
  p.cell_um = 5000;  // finer than the map
  assert_true(rejects(p));
  p = {};
  p.heading_bits = 7;
  assert_true(rejects(p));
  assert_false(rejects({}));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_grid_shape),
      cmocka_unit_test(test_straight_wall_by_hand),
      cmocka_unit_test(test_corner_by_hand),
      cmocka_unit_test(test_open_floor_by_hand),
      cmocka_unit_test(test_khepera_sensors_along_a_wall),
      cmocka_unit_test(test_rejects_bad_parameters),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
