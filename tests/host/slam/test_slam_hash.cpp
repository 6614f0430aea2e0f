// Bit-exactness of the fixed-point SLAM across byte orders: the loop
// scenario of slam_scenario.hpp runs on x86-64 (label host) and under
// qemu-m68k (label m68k), and both must print the hash of the final
// particles and maps that slam_expected_hash.txt records (produced on
// x86-64). Portable harness (tests/support/khep_check.h).
//
//   test_slam_hash <expected-hash-file>     check (exit 1 on mismatch)
//   test_slam_hash --print                  print the hash only
#include <cinttypes>
#include <cstdio>
#include <cstring>

#include "expected_hash.hpp"
#include "khep_check.h"
#include "slam_scenario.hpp"

namespace {

namespace st = khep::slam::testing;

uint64_t g_hash = 0;

void test_loop_runs_and_hashes(void) {
  khep::slam::SlamParams p;
  p.particles = 20;
  p.seed = 20261224;
  const st::ScenarioResult r = st::RunLoop(p);
  printf("  updates %d, resamplings %" PRIu64 ", end error %" PRId64 " um (odometry %" PRId64
         " um), distinct tiles %zu bytes (%zu tiles held)\n",
         r.updates, r.resamples, r.slam_err_um, r.odom_err_um, r.tile_bytes, r.tiles_all);
  KCHECK(r.updates > 200);
  KCHECK(r.resamples > 0);  // the resampler ran, with its random offset
  g_hash = r.hash;
  printf("  particles and maps hash %016" PRIx64 "\n", g_hash);
}

}  // namespace

int main(int argc, char** argv) {
  return khep::testing::RunHashProgram("test_slam_hash", argc, argv, test_loop_runs_and_hashes,
                                       "test_loop_runs_and_hashes", &g_hash);
}
