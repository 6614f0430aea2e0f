// host/localisation end to end: a simulated Khepera II drives around a
// known arena (this test's own floating-point ray caster, not the filter's
// table), with noisy odometry and noisy IR readings through the response
// curve, and the Localiser must track it from a known start, find it from an
// unknown start (global localisation), and recover after a kidnap.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cell_map.hpp"
#include "cmocka_cpp.hpp"
#include "ir_response.hpp"
#include "localiser.hpp"

namespace {

namespace loc = khep::localisation;
using khep::mapping::CellMap;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRes = 0.005;  // m

// A 1.0 x 1.5 m arena with 10 mm border walls, shallow bumps on the walls
// and two boxes beside the loop the robot drives, so that no stretch of the
// loop looks like another for long.
CellMap Arena() {
  CellMap m;
  m.width = 200;
  m.height = 300;
  m.resolution_um = 5000;
  m.cells.assign(200 * 300, 0);
  auto box = [&m](double x0, double y0, double x1, double y1) {  // metres
    for (int y = static_cast<int>(std::lround(y0 / kRes)); y < static_cast<int>(std::lround(y1 / kRes)); y++)
      for (int x = static_cast<int>(std::lround(x0 / kRes)); x < static_cast<int>(std::lround(x1 / kRes)); x++)
        m.cells[static_cast<size_t>(y) * 200 + x] = 100;
  };
  box(0, 0, 1.0, 0.01);
  box(0, 1.49, 1.0, 1.5);
  box(0, 0, 0.01, 1.5);
  box(0.99, 0, 1.0, 1.5);
  box(0.01, 0.40, 0.02, 0.46);  // bumps, 10 mm deep
  box(0.30, 1.48, 0.34, 1.49);
  box(0.98, 0.90, 0.99, 1.00);
  box(0.60, 0.01, 0.70, 0.02);
  box(0.13, 0.60, 0.20, 0.70);  // boxes beside the loop
  box(0.70, 1.28, 0.80, 1.36);
  return m;
}

// The test's own exact ray cast (grid traversal in doubles), metres; < 0
// when nothing is hit within max_m.
double Cast(const CellMap& m, double x, double y, double a, double max_m) {
  const double px = x / kRes, py = y / kRes, dx = std::cos(a), dy = std::sin(a);
  long ix = static_cast<long>(std::floor(px)), iy = static_cast<long>(std::floor(py));
  auto occ = [&m](long i, long j) { return m.at(static_cast<int32_t>(i), static_cast<int32_t>(j)) == 100; };
  if (occ(ix, iy)) return 0;
  const double tdx = std::fabs(dx) < 1e-12 ? 1e300 : 1 / std::fabs(dx);
  const double tdy = std::fabs(dy) < 1e-12 ? 1e300 : 1 / std::fabs(dy);
  double tx = std::fabs(dx) < 1e-12 ? 1e300 : (dx > 0 ? ix + 1 - px : px - ix) * tdx;
  double ty = std::fabs(dy) < 1e-12 ? 1e300 : (dy > 0 ? iy + 1 - py : py - iy) * tdy;
  for (;;) {
    double t;
    if (tx < ty) {
      t = tx;
      tx += tdx;
      ix += dx > 0 ? 1 : -1;
    } else {
      t = ty;
      ty += tdy;
      iy += dy > 0 ? 1 : -1;
    }
    if (t * kRes > max_m) return -1;
    if (occ(ix, iy)) return t * kRes;
  }
}

// Deterministic Gaussian noise for the simulation (not the filter's Rng).
struct Noise {
  uint64_t s;
  double Uniform() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return ((s >> 11) + 0.5) / 9007199254740992.0;
  }
  double Gauss() { return std::sqrt(-2 * std::log(Uniform())) * std::cos(2 * kPi * Uniform()); }
};

struct Sim {
  CellMap map = Arena();
  khep::mapping::IrResponse curve;
  std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  Noise noise{12345};
  double x = 0.065, y = 0.2, th = kPi / 2;  // truth
  double ox = 0, oy = 0, oth = 0;          // odometry (its own frame)
  double t_s = 0;

  // Drive: forward ds metres and turn dth radians; odometry sees it with
  // 1 % distance error and some heading noise.
  void Move(double ds, double dth) {
    x += ds * std::cos(th + dth / 2);
    y += ds * std::sin(th + dth / 2);
    th += dth;
    const double ods = ds * (1.01 + 0.02 * noise.Gauss());
    const double odth = dth * 1.01 + 0.0005 * noise.Gauss() * (std::fabs(ds) > 0 ? 1 : 0) +
                        0.01 * std::fabs(dth) * noise.Gauss();
    ox += ods * std::cos(oth + odth / 2);
    oy += ods * std::sin(oth + odth / 2);
    oth += odth;
    t_s += 0.02;
  }
  loc::Pose Odom() const {
    const double turns = oth / (2 * kPi);
    return {static_cast<int32_t>(std::lround(ox * 1e6)), static_cast<int32_t>(std::lround(oy * 1e6)),
            static_cast<uint32_t>(static_cast<int64_t>(std::llround((turns - std::floor(turns)) * 4294967296.0)))};
  }
  // Raw readings: the true distance from each sensor's pose, 5 % range
  // noise, 5 % raw noise, through the response curve; "nothing" reads the
  // noise floor (20..60).
  void Read(uint16_t raw[8]) {
    for (int j = 0; j < 8; j++) {
      const loc::IrSensorPose& s = sensors[static_cast<size_t>(j)];
      const double sx = x + std::cos(th) * s.x_um * 1e-6 - std::sin(th) * s.y_um * 1e-6;
      const double sy = y + std::sin(th) * s.x_um * 1e-6 + std::cos(th) * s.y_um * 1e-6;
      const double a = th + static_cast<int32_t>(s.heading) * (2 * kPi / 4294967296.0);
      const double d = Cast(map, sx, sy, a, 0.07);
      double v = 20 + 40 * noise.Uniform();
      if (d >= 0) {
        const double dn = d * (1 + 0.05 * noise.Gauss());
        v = std::max(v, curve.RawAt(static_cast<int32_t>(std::lround(dn * 1e6))) * (1 + 0.05 * noise.Gauss()));
      }
      raw[j] = static_cast<uint16_t>(std::clamp(std::lround(v), 0L, 1023L));
    }
  }
};

// The loop: an inner rectangle 55 mm from the border walls, clockwise with
// the wall on the robot's left, in 2 mm / 3 deg steps of (forward m, turn rad).
std::vector<std::pair<double, double>> Loop() {
  std::vector<std::pair<double, double>> v;
  auto go = [&v](double len) {
    for (int i = 0; i < static_cast<int>(std::lround(len / 0.002)); i++) v.push_back({0.002, 0});
  };
  auto right = [&v]() {
    for (int i = 0; i < 30; i++) v.push_back({0, -3 * kPi / 180});
  };
  go(1.235);  // from (0.065, 0.2) up the left wall to y = 1.435
  right();
  go(0.87);   // along the top wall to x = 0.935
  right();
  go(1.37);   // down the right wall to y = 0.065
  right();
  go(0.87);   // along the bottom wall to x = 0.065
  right();
  go(0.135);  // back to the start
  return v;
}

struct Run {
  double rmse_mm = 0, heading_rmse_deg = 0, final_err_mm = 0;
  int converged_at = -1;  // first update confident and within 30 mm / 10 deg
  int updates = 0;
};

double AngleDiff(double a, double b) { return std::remainder(a - b, 2 * kPi); }

// Drive `loops` loops. With kidnap_half, half way through the robot is
// carried half a loop ahead along its own path (the odometry does not
// notice), and scoring of convergence starts again there.
Run Drive(loc::Localiser* l, Sim* sim, int loops, int score_from, bool kidnap_half = false) {
  Run r;
  const auto loop = Loop();
  uint16_t raw[8];
  sim->Read(raw);
  l->Update(0, sim->Odom(), raw, 8);
  double se = 0, sh = 0;
  int scored = 0;
  const size_t total = loop.size() * static_cast<size_t>(loops);
  size_t offset = 0;
  bool kidnapped = false;
  for (size_t k = 0; k < total; k++) {
    if (kidnap_half && k == total / 2) {
      offset = loop.size() / 2;
      Sim ghost;  // replays the path from the start, without noise
      for (size_t j = 0; j < k + offset; j++) {
        const auto& c = loop[j % loop.size()];
        ghost.x += c.first * std::cos(ghost.th + c.second / 2);
        ghost.y += c.first * std::sin(ghost.th + c.second / 2);
        ghost.th += c.second;
      }
      sim->x = ghost.x;
      sim->y = ghost.y;
      sim->th = ghost.th;
      kidnapped = true;
    }
    const auto& cmd = loop[(k + offset) % loop.size()];
    sim->Move(cmd.first, cmd.second);
    sim->Read(raw);
    if (!l->Update(static_cast<uint32_t>(sim->t_s * 1000), sim->Odom(), raw, 8)) continue;
    r.updates++;
    const loc::Estimate& e = l->estimate();
    const double ex = e.mean.x_um * 1e-6 - sim->x, ey = e.mean.y_um * 1e-6 - sim->y;
    const double eh = AngleDiff(static_cast<int32_t>(e.mean.theta) * (2 * kPi / 4294967296.0), sim->th);
    const double err = std::hypot(ex, ey);
    if (r.converged_at < 0 && e.confident && err < 0.03 && std::fabs(eh) < 10 * kPi / 180 &&
        (!kidnap_half || kidnapped))
      r.converged_at = r.updates;
    if (r.updates >= score_from) {
      se += err * err;
      sh += eh * eh;
      scored++;
    }
    r.final_err_mm = err * 1000;
  }
  r.rmse_mm = scored ? std::sqrt(se / scored) * 1000 : 0;
  r.heading_rmse_deg = scored ? std::sqrt(sh / scored) * 180 / kPi : 0;
  return r;
}

loc::LocaliserConfig Config() {
  loc::LocaliserConfig c;
  c.filter.n_max = 3000;
  return c;
}

void test_tracks_from_a_known_start(void** state) {
  (void)state;
  Sim sim;
  loc::Localiser l(sim.map, Config());
  l.StartAt({static_cast<int32_t>(sim.x * 1e6), static_cast<int32_t>(sim.y * 1e6), 0x40000000u});
  const Run r = Drive(&l, &sim, 1, 1);
  print_message("known start: %d updates, position RMSE %.1f mm, heading RMSE %.2f deg, final %.1f mm, "
                "%u particles\n",
                r.updates, r.rmse_mm, r.heading_rmse_deg, r.final_err_mm, l.estimate().particles);
  assert_true(r.updates > 1500);
  assert_true(r.rmse_mm < 15);
  assert_true(r.heading_rmse_deg < 3);
  assert_true(r.final_err_mm < 20);
}

void test_global_localisation_converges(void** state) {
  (void)state;
  Sim sim;
  loc::Localiser l(sim.map, Config());
  l.StartGlobal();
  assert_int_equal(l.estimate().particles, 3000);
  assert_false(l.estimate().confident);
  const Run r = Drive(&l, &sim, 2, 0);
  print_message("global start: converged at update %d of %d, final error %.1f mm\n", r.converged_at,
                r.updates, r.final_err_mm);
  assert_true(r.converged_at > 0);
  assert_true(r.final_err_mm < 30);
}

void test_recovers_from_a_kidnap(void** state) {
  (void)state;
  Sim sim;
  loc::Localiser l(sim.map, Config());
  l.StartAt({static_cast<int32_t>(sim.x * 1e6), static_cast<int32_t>(sim.y * 1e6), 0x40000000u});
  const Run r = Drive(&l, &sim, 2, 0, true);
  print_message("kidnap: reconverged at update %d of %d, final error %.1f mm\n", r.converged_at,
                r.updates, r.final_err_mm);
  assert_true(r.converged_at > 0);
  assert_true(r.final_err_mm < 30);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_tracks_from_a_known_start),
      cmocka_unit_test(test_global_localisation_converges),
      cmocka_unit_test(test_recovers_from_a_kidnap),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
