// The khep-sim argument list of `khepd run --sim` (SimArguments): every
// option in its order, the answer wait only in fast mode.
#include <string>
#include <vector>

#include "khep/app/sim_process.hpp"

#include "cmocka_cpp.hpp"

namespace {

using namespace khep;

void test_sim_arguments(void** state) {
  (void)state;
  app::SimLaunch l;
  l.world_file = "/w/box.yaml";
  l.link_path = "/o/sim.pty";
  l.out_dir = "/o/sim";
  l.baud = 115200;
  std::vector<std::string> want = {"--world", "/w/box.yaml", "--link", "/o/sim.pty",
                                   "--out",   "/o/sim",      "--baud", "115200"};
  assert_true(app::SimArguments(l) == want);
  // Every option, in khepd's order; the answer wait only with --fast.
  l.wait_for_answers = true;
  assert_true(app::SimArguments(l) == want);
  l.fast = true;
  l.seed = 7;
  l.kidnaps = {"60:0.4,0.6,1.57"};
  l.dead_sensors = {1, 2};
  l.stuck_sensors = {5};
  l.stock = true;
  l.baud = 9600;
  want = {"--world",
          "/w/box.yaml",
          "--link",
          "/o/sim.pty",
          "--out",
          "/o/sim",
          "--fast",
          "--fast-wait-ms",
          "10000",
          "--seed",
          "7",
          "--kidnap",
          "60:0.4,0.6,1.57",
          "--dead-sensor",
          "1",
          "--dead-sensor",
          "2",
          "--stuck-sensor",
          "5",
          "--protocol",
          "stock",
          "--baud",
          "9600"};
  assert_true(app::SimArguments(l) == want);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sim_arguments),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
