// Bit-exactness of the fixed-point localiser across byte orders: the same
// integer-only scenario runs on x86-64 (label host) and under qemu-m68k
// (label m68k), and both must print the hash of the final particle set that
// amcl_expected_hash.txt records (produced on x86-64). Portable harness
// (tests/support/khep_check.h): CMocka is not built for m68k.
//
// The scenario uses integer code only, so its inputs are identical on every
// target: a 0.6 x 0.4 m arena at 10 mm with two boxes, a truth path of
// straight runs and turns along the walls (one a turn on the spot),
// odometry equal to the truth but for turns 4 % too large (so the online
// odometry calibration fits something), readings from the exact grid ray
// cast of each Khepera sensor through the rnr-sdk response curve,
// KLD-sampling and augmented MCL switched on, and a kidnap half way so
// injection runs too (augmented MCL recovers from it without counting as
// lost; test_resampler covers the search after a loss).
//
//   test_amcl_hash <expected-hash-file>     check (exit 1 on mismatch)
//   test_amcl_hash --print                  print the hash only
#include <khep/fixed.h>

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <vector>

#include "exact_scan.hpp"
#include "expected_hash.hpp"
#include "khep/localisation/localiser.hpp"
#include "khep/mapping/cell_map.hpp"
#include "khep_check.h"

namespace {

namespace loc = khep::localisation;

uint64_t g_hash = 0;

khep::mapping::CellMap Arena() {
  // Walls two cells thick; two boxes break the symmetry.
  return loc::testing::BoxArena(60, 40, 10000,
                                {{0, 0, 59, 1},
                                 {0, 38, 59, 39},
                                 {0, 0, 1, 39},
                                 {58, 0, 59, 39},
                                 {20, 14, 27, 19},
                                 {40, 26, 44, 37}});
}

loc::LocaliserConfig Config() {
  loc::LocaliserConfig c;
  c.filter.n_min = 60;
  c.filter.n_max = 300;
  c.filter.seed = 20240611;
  c.beam_map.dir_bits = 6;
  c.start_particles = 200;
  c.update_min_trans_um = 4000;
  c.calibrated_turn_rad2 = 4;  // the calibration lowers alpha1 here too
  return c;
}

// Integer truth path: a list of (forward um, turn angle32) segments in
// 5 mm / 5 deg steps.
struct Step {
  int32_t forward_um;
  int32_t turn;
};

std::vector<Step> Path() {
  const int32_t deg5 = static_cast<int32_t>(loc::Angle32FromMdeg(5000));
  std::vector<Step> s;
  auto run = [&s](int n, int32_t fwd, int32_t turn) {
    for (int i = 0; i < n; i++) s.push_back({fwd, turn});
  };
  run(60, 5000, 0);  // 0.3 m along the bottom wall
  run(72, 0, deg5);  // a turn on the spot there (the calibration's equation)
  run(10, 5000, 0);
  run(18, 0, deg5);  // turn left 90 deg
  run(30, 5000, 0);
  run(18, 0, deg5);
  run(40, 5000, 0);
  run(9, 2000, -deg5);
  run(30, 5000, 0);
  return s;
}

void test_scenario_runs_and_hashes(void) {
  const khep::mapping::CellMap map = Arena();
  loc::Localiser l(map, Config());
  const loc::BeamMap& bm = l.beam_map();
  const std::vector<loc::IrSensorPose> sensors = loc::KheperaIrSensorPoses();
  const khep::mapping::IrResponse curve;

  loc::Pose truth{100000, 60000, 0};  // 100 mm right of the origin, facing +x
  loc::Pose odom = truth;
  l.StartAt(truth);
  uint32_t t_ms = 0;
  int updates = 0, injected = 0, resamples = 0;
  const std::vector<Step> path = Path();
  for (size_t k = 0; k < path.size(); k++) {
    const Step& st = path[k];
    // Move the truth and the odometry by the same step, the odometry's
    // turns 4 % too large (a wheel base 4 % short), so the online
    // calibration has something to fit; the odometry never sees the kidnap.
    auto advance = [&st](loc::Pose* p, int32_t turn) {
      p->theta += static_cast<uint32_t>(turn / 2);
      p->x_um +=
          static_cast<int32_t>((static_cast<int64_t>(st.forward_um) * angle32_cos(p->theta)) >> 30);
      p->y_um +=
          static_cast<int32_t>((static_cast<int64_t>(st.forward_um) * angle32_sin(p->theta)) >> 30);
      p->theta += static_cast<uint32_t>(turn - turn / 2);
    };
    advance(&truth, st.turn);
    advance(&odom, st.turn + st.turn / 25);
    if (k == path.size() / 2) {  // kidnap: 120 mm right, 150 mm up, 45 deg left
      truth.x_um += 120000;
      truth.y_um += 150000;
      truth.theta += 0x20000000u;
    }
    uint16_t raw[8];
    loc::testing::ExactScan(bm, sensors, curve, truth, 20, raw);
    t_ms += 50;
    if (l.Update(t_ms, odom, raw, 8)) {
      updates++;
      injected += l.last_resample().injected;
      resamples += l.last_resample().resampled;
    }
  }
  KCHECK(updates > 100);
  KCHECK(injected > 0);  // the kidnap exercised augmented MCL
  printf("  resamplings %d, injected particles %d\n", resamples, injected);
  const loc::Estimate& e = l.estimate();
  printf("  updates %d, particles %u, estimate (%" PRId32 ", %" PRId32 ") um, truth (%" PRId32
         ", %" PRId32 ") um, confident %d\n",
         updates, e.particles, e.mean.x_um, e.mean.y_um, truth.x_um, truth.y_um,
         e.confident ? 1 : 0);
  KCHECK(l.odom_calibration().equations() > 0);  // and the odometry calibration
  printf("  odometry calibration: %u equations, turn scale %" PRId32 " / 65536, alpha1 %" PRId32
         " / 65536\n",
         l.odom_calibration().equations(), l.odom_calibration().rot_q16(),
         l.motion_model().params().alpha1);
  g_hash = l.filter().Hash();
  printf("  particle-set hash %016" PRIx64 "\n", g_hash);
}

}  // namespace

int main(int argc, char** argv) {
  return khep::testing::RunHashProgram("test_amcl_hash", argc, argv, test_scenario_runs_and_hashes,
                                       "test_scenario_runs_and_hashes", &g_hash);
}
