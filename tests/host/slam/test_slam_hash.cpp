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

#include "khep_check.h"
#include "slam_scenario.hpp"

namespace {

namespace st = khep::slam::testing;

const char* g_expected_path = nullptr;
bool g_print_only = false;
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

void test_hash_matches_x86_64(void) {
  if (g_print_only) return;
  FILE* f = std::fopen(g_expected_path, "r");
  KCHECK(f != nullptr);
  if (!f) {
    printf("  cannot open %s\n", g_expected_path);
    return;
  }
  char line[128] = {0};
  uint64_t want = 0;
  bool found = false;
  while (std::fgets(line, sizeof line, f)) {
    if (line[0] == '#') continue;
    if (std::sscanf(line, "%" SCNx64, &want) == 1) {
      found = true;
      break;
    }
  }
  std::fclose(f);
  KCHECK(found);
  if (found && want != g_hash)
    printf("  expected %016" PRIx64 ", got %016" PRIx64 "\n", want, g_hash);
  KCHECK(found && want == g_hash);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    printf("usage: test_slam_hash <expected-hash-file> | --print\n");
    return 2;
  }
  g_print_only = std::strcmp(argv[1], "--print") == 0;
  g_expected_path = argv[1];
  static const struct kcheck_case cases[] = {
      KCASE(test_loop_runs_and_hashes),
      KCASE(test_hash_matches_x86_64),
  };
  return kcheck_run("test_slam_hash", cases, KCHECK_COUNT(cases));
}
