// host/localisation IR beam model: the ray table against the exact cast, the
// measurement table against hand-computed probabilities (the response curve,
// sigma from the curve's slope, the mixture), and per-particle likelihoods
// from the sensors' real poses.
#include <algorithm>
#include <cmath>
#include <vector>

#include "khep/localisation/beam_map.hpp"
#include "khep/localisation/ir_beam_model.hpp"
#include "khep/localisation/particle_filter.hpp"
#include "khep/localisation/rng.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep/mapping/ir_response.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace loc = khep::localisation;
using khep::mapping::CellMap;
using khep::mapping::IrResponse;

constexpr double kPi = 3.14159265358979323846;

// 0.5 x 0.5 m at 5 mm: border walls, a wall block at x in [300, 320) mm for
// y in [100, 400) mm, and a small square box.
CellMap TestMap() {
  CellMap m;
  m.width = m.height = 100;
  m.resolution_um = 5000;
  m.cells.assign(100 * 100, 0);
  auto box = [&m](int x0, int y0, int x1, int y1) {
    for (int y = y0; y <= y1; y++)
      for (int x = x0; x <= x1; x++) m.cells[static_cast<size_t>(y) * 100 + x] = 100;
  };
  box(0, 0, 99, 1);
  box(0, 98, 99, 99);
  box(0, 0, 1, 99);
  box(98, 0, 99, 99);
  box(60, 20, 63, 79);
  box(20, 70, 29, 79);
  return m;
}

uint32_t Deg(double d) { return loc::Angle32FromMdeg(std::llround(d * 1000)); }

void test_exact_cast_by_hand(void** state) {
  (void)state;
  const loc::BeamMap bm(TestMap());
  // From (250, 250) mm facing +x: the wall block starts at x = 300 mm.
  assert_int_equal(bm.CastExact(250000, 250000, 0, 60000), 50000);
  assert_int_equal(bm.CastExact(250000, 250000, 0, 49000), loc::BeamMap::kNoHit);
  // Facing -x from (40, 250) mm: the border wall ends at x = 10 mm.
  assert_int_equal(bm.CastExact(40000, 250000, Deg(180), 60000), 30000);
  // 45 deg towards the wall: hits x = 300 mm after 50 * sqrt(2) mm.
  const int32_t d = bm.CastExact(250000, 250000, Deg(45), 100000);
  assert_true(std::abs(d - 70711) <= 2);
  // Starting inside an obstacle reads 0.
  assert_int_equal(bm.CastExact(305000, 250000, Deg(90), 60000), 0);
}

void test_table_matches_exact_cast(void** state) {
  (void)state;
  const loc::BeamMap bm(TestMap());
  loc::Rng rng(3);
  std::vector<double> err;
  int agree = 0, total = 0;
  for (int i = 0; i < 20000; i++) {
    const int32_t x = 15000 + static_cast<int32_t>(rng.Below(470000));
    const int32_t y = 15000 + static_cast<int32_t>(rng.Below(470000));
    const uint32_t h = rng.Next();
    const int32_t exact = bm.CastExact(x, y, h, 60000 - 1);
    const int32_t fast = bm.Range(x, y, h);
    const bool hit_e = exact != loc::BeamMap::kNoHit, hit_f = fast != loc::BeamMap::kNoHit;
    total++;
    agree += hit_e == hit_f;
    if (hit_e && hit_f) err.push_back(std::fabs(exact - fast) / 1000.0);
  }
  std::sort(err.begin(), err.end());
  const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
  print_message(
      "ray table vs exact: %zu hits, median |err| %.3f mm, p95 %.3f mm, hit/miss agree %.2f %%\n",
      err.size(), median, p95, 100.0 * agree / total);
  assert_true(err.size() > 2000);
  assert_true(median < 0.5);
  assert_true(p95 < 3.0);
  assert_true(agree > 0.97 * total);
}

// Gaussian mass of [a, b) for N(mu, s).
double Mass(double a, double b, double mu, double s) {
  return 0.5 *
         (std::erf((b - mu) / (s * std::sqrt(2.0))) - std::erf((a - mu) / (s * std::sqrt(2.0))));
}

void test_measurement_table_by_hand(void** state) {
  (void)state;
  const loc::BeamMap bm(TestMap());
  const IrResponse curve;
  loc::IrBeamParams p;  // defaults: 60 mm, 1.024 mm bins, 850/50/100/30
  const loc::IrBeamModel m(&bm, curve, p);
  const int bins = m.bins();
  assert_int_equal(bins, 59);  // ceil(60000 / 1024)
  // Readings: the curve's value at 60 mm (125) is the last hit; below reads
  // nothing; saturation reads as the nearest table distance, 8 mm.
  assert_int_equal(m.MeasuredBin(124), bins);
  assert_int_equal(m.MeasuredBin(125), 58);
  assert_int_equal(m.MeasuredBin(275), 29);  // 30 mm -> bin 30000 / 1024 = 29
  assert_int_equal(m.MeasuredBin(1023), 7);
  assert_int_equal(m.ExpectedBin(loc::BeamMap::kNoHit), bins);
  assert_int_equal(m.ExpectedBin(60000), bins);
  assert_int_equal(m.ExpectedBin(30000), 29);

  const double lsb = 1.0 / 65536;
  for (int e : {12, 29, 45, 58}) {
    // sigma: 18 % of the reflected signal (raw - the far value 80) and 6
    // counts of floor noise in quadrature, over the curve's slope, with
    // 1.5 mm of model error in quadrature, at the bin centre.
    const double r = (e + 0.5) * 1.024;  // mm
    const double signal = curve.RawAt(static_cast<int32_t>(std::lround(r * 1000))) - 80.0;
    const double slope = curve.SlopeRawPerM(static_cast<int32_t>(std::lround(r * 1000))) / 1000.0;
    const double sigma = std::max(1.0, std::hypot(std::hypot(0.18 * signal, 6.0) / slope, 1.5));
    assert_true(std::fabs(m.SigmaUm(e) / 1000.0 - sigma) < 0.002);
    // p(measured bin e | expected e): the binned Gaussian (mass below 0
    // folded into bin 0) and the uniform share of z_rand.
    const double g = Mass(e * 1.024, (e + 1) * 1.024, r, sigma);
    const double want_hit = std::log2(0.85 * g + 0.05 / bins);
    const double got_hit = m.LogProb(e, e) * lsb;
    // "Nothing" although an obstacle is expected: z_miss plus the Gaussian
    // mass beyond the last bin.
    const double beyond = Mass(bins * 1.024, 1e9, r, sigma);
    const double want_none = std::log2(0.85 * beyond + 0.1);
    const double got_none = m.LogProb(bins, e) * lsb;
    // A reading 10 bins off: nearly only z_rand.
    const int off = e >= 10 ? e - 10 : e + 10;
    const double want_off =
        std::log2(0.85 * Mass(off * 1.024, (off + 1) * 1.024, r, sigma) + 0.05 / bins);
    print_message(
        "e %2d: sigma %.2f mm, log2 p(e|e) %.4f (hand %.4f), p(none|e) %.4f (%.4f), "
        "p(e+-10|e) %.3f (%.3f)\n",
        e, sigma, got_hit, want_hit, got_none, want_none, m.LogProb(off, e) * lsb, want_off);
    assert_true(std::fabs(got_hit - want_hit) < 0.05);
    assert_true(std::fabs(got_none - want_none) < 0.01);
    assert_true(std::fabs(m.LogProb(off, e) * lsb - want_off) < 0.02);
  }
  // Nothing expected: 1 - z_false for "nothing", z_false / bins otherwise.
  assert_true(std::fabs(m.LogProb(bins, bins) * lsb - std::log2(0.97)) < 1e-4);
  assert_true(std::fabs(m.LogProb(20, bins) * lsb - std::log2(0.03 / bins)) < 1e-4);
  // Each row of expected bins sums to one over the measured bins.
  for (int e = 0; e <= bins; e += 7) {
    double sum = 0;
    for (int z = 0; z <= bins; z++) sum += std::exp2(m.LogProb(z, e) * lsb);
    assert_true(std::fabs(sum - 1) < 2e-3);
  }
}

void test_particle_likelihood_uses_sensor_poses(void** state) {
  (void)state;
  const loc::BeamMap bm(TestMap());
  const IrResponse curve;
  loc::IrBeamParams p;
  p.sensors = loc::PlayerIrSensorPoses();  // the geometry below
  p.weight_pm = 1000;                      // the sums below are of whole table entries
  const loc::IrBeamModel m(&bm, curve, p);
  // Robot at (250, 250) mm facing +x, 50 mm from the wall block. Sensors 2
  // and 3 sit 25 mm ahead (y +-6 mm) looking forward: 25 mm from the wall.
  // Sensors 1 and 4 at (19, +-17) looking 45 deg left and right: the wall at
  // x = 300 mm is (300 - 269) * sqrt(2) = 43.8 mm away along them. The
  // others (sides, rear) see nothing within 60 mm.
  loc::ParticleSet ps;
  ps.resize(3);
  ps.set_pose(0, {250000, 250000, 0});
  ps.set_pose(1, {250000, 250000, Deg(180)});  // facing away
  ps.set_pose(2, {310000, 250000, 0});         // inside the wall block
  loc::IrBeamModel::Input z;
  z.count = 8;
  for (int j = 0; j < 8; j++) z.raw[j] = 0;  // nothing, unless set below
  z.raw[2] = static_cast<uint16_t>(curve.RawAt(25000));
  z.raw[3] = static_cast<uint16_t>(curve.RawAt(25000));
  z.raw[1] = static_cast<uint16_t>(curve.RawAt(43841));
  z.raw[4] = z.raw[1];
  q16_16_t ll[3];
  const q16_16_t best = m.LogLikelihood(z, ps, ll);
  // Hand sum for particle 0: sensors 1-4 hit where expected, the other four
  // read nothing where nothing is expected.
  const int b = m.bins();
  const q16_16_t want0 = m.LogProb(m.MeasuredBin(z.raw[2]), m.ExpectedBin(25000)) * 2 +
                         m.LogProb(m.MeasuredBin(z.raw[1]), m.ExpectedBin(43841)) * 2 +
                         m.LogProb(b, b) * 4;
  print_message("ll facing %.3f (hand %.3f), facing away %.3f, in the wall %.3f, best %.3f bits\n",
                ll[0] / 65536.0, want0 / 65536.0, ll[1] / 65536.0, ll[2] / 65536.0, best / 65536.0);
  assert_true(std::abs(ll[0] - want0) <= 65536 / 2);  // the ray table may be a bin off
  assert_true(ll[0] > ll[1] + 10 * 65536);            // facing away explains nothing
  assert_true(ll[0] <= best);
  assert_true(ll[2] < ll[1]);  // inside an obstacle: penalised
  assert_true(bm.IsFree(250000, 250000));
  assert_true(!bm.IsFree(310000, 250000));
  assert_true(!bm.IsFree(250000, 30000));  // 20 mm from the bottom wall: no clearance
  (void)kPi;
}

void test_free_space_sampler(void** state) {
  (void)state;
  const loc::BeamMap bm(TestMap());
  loc::Rng rng(9);
  double mean_x = 0;
  for (int i = 0; i < 5000; i++) {
    const loc::Pose p = bm.SampleFree(&rng);
    assert_true(bm.IsFree(p.x_um, p.y_um));
    mean_x += p.x_um / 5000.0;
  }
  // Free space spans x in about [35, 465] mm, less the obstacles.
  assert_true(mean_x > 200000 && mean_x < 300000);
}

// A built map's unknown floor (unknown_is_floor): a particle may stand on it
// at clearance from walls, the samplers never draw it, and a beam passes it.
void test_unknown_floor(void** state) {
  (void)state;
  CellMap m = TestMap();
  // Unknown over x in [100, 200) mm, y in [200, 300) mm: 50 mm from any wall.
  for (int y = 40; y < 60; y++)
    for (int x = 20; x < 40; x++) m.cells[static_cast<size_t>(y) * 100 + x] = 255;
  // And beside the right-hand wall block (x 300 mm), within its clearance.
  for (int y = 40; y < 60; y++) m.cells[static_cast<size_t>(y) * 100 + 58] = 255;
  const loc::BeamMap drawn(m);
  assert_false(drawn.IsFree(150000, 250000));  // off: unknown is no place for a particle
  loc::BeamMapParams p;
  p.unknown_is_floor = true;
  const loc::BeamMap built(m, p);
  assert_true(built.IsFree(150000, 250000));
  assert_false(built.IsFree(292500, 250000));  // 7.5 mm from the wall block: no clearance
  assert_int_equal(built.free_cell_count(), drawn.free_cell_count());
  loc::Rng rng(3);
  for (int i = 0; i < 5000; i++) {
    const loc::Pose q = built.SampleFree(&rng);
    const int ix = q.x_um / 5000, iy = q.y_um / 5000;
    assert_int_equal(m.cells[static_cast<size_t>(iy) * 100 + ix], 0);
  }
  // A beam east from x 50 mm through the unknown patch reaches the wall block.
  assert_int_equal(built.CastExact(50000, 250000, 0, 400000), 250000);
  assert_int_equal(drawn.CastExact(50000, 250000, 0, 400000), 250000);
}

// close_wall_gaps: unknown beside a wall is wall; a gap the IR missed,
// unknown behind, stops a beam. Unknown away from walls does not.
void test_wall_gaps_closed(void** state) {
  (void)state;
  CellMap m = TestMap();
  // The wall block (x 300..320 mm) loses its cells for y 245..255 mm (two
  // cells), the gap and everything behind it to the right wall unknown.
  for (int y = 49; y < 51; y++)
    for (int x = 60; x < 98; x++) m.cells[static_cast<size_t>(y) * 100 + x] = 255;
  // An unknown patch in the open, 50 mm from walls.
  for (int y = 10; y < 14; y++)
    for (int x = 40; x < 44; x++) m.cells[static_cast<size_t>(y) * 100 + x] = 255;
  loc::BeamMapParams p;
  p.unknown_is_floor = true;
  const loc::BeamMap open(m, p);
  p.close_wall_gaps = true;
  const loc::BeamMap closed(m, p);
  // East from x 250 mm along y 250 mm: through the gap to the right wall
  // (x 490 mm), or stopped at the unknown cells beside the block (x 300 mm).
  assert_int_equal(open.CastExact(250000, 250000, 0, 400000), 240000);
  assert_int_equal(closed.CastExact(250000, 250000, 0, 400000), 50000);
  // North from (210, 30) mm across the open patch (y 50..70 mm): up to the
  // top wall at y 490 mm either way.
  assert_int_equal(closed.CastExact(210000, 30000, Deg(90), 500000), 460000);
  assert_int_equal(open.CastExact(210000, 30000, Deg(90), 500000), 460000);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_exact_cast_by_hand),
      cmocka_unit_test(test_table_matches_exact_cast),
      cmocka_unit_test(test_measurement_table_by_hand),
      cmocka_unit_test(test_particle_likelihood_uses_sensor_poses),
      cmocka_unit_test(test_free_space_sampler),
      cmocka_unit_test(test_unknown_floor),
      cmocka_unit_test(test_wall_gaps_closed),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
