// Determinism and the command line of the real khep-sim binary:
//  - same seed, same scripted host: the same bytes on the pty, run after run;
//    another seed: different bytes (the noise is real);
//  - --duration stops by itself (exit 0), --kidnap teleports at sim time T
//    (ground truth and event log), --dead-sensor / --stuck-sensor;
//  - exit codes: --help 0, bad option 2, bad world 2, kidnap into a wall 2.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sim_session.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

const char* g_sim = nullptr;

// One fast-mode run driven by a scripted host that answers every TELEMETRY
// (forward, then a turn, then stop). Returns the raw bytes received up to
// the end of the 150th TELEMETRY frame.
std::string ScriptedRun(const char* seed, int32_t* final_left = nullptr) {
  simtest::SimProcess sim;
  assert_true(sim.Start(g_sim, {"--world", "../tools/sim/worlds/iar2016.yaml", "--fast", "--seed",
                                seed, "--fast-wait-ms", "2000"}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  simtest::FrameClient c(fd);
  struct khep_frame f;
  int n = 0;
  struct khep_telemetry t = {};
  while (n < 150) {
    assert_true(c.Next(&f, 10));
    if (f.id != KHEP_MSG_TELEMETRY) continue;
    ++n;
    assert_int_equal(khep_telemetry_unpack(&t, f.payload, f.len), 0);
    if (n < 60)
      assert_true(c.SetSpeed(15, 15));
    else if (n < 110)
      assert_true(c.SetSpeed(-8, 8));
    else
      assert_true(c.SetSpeed(0, 0));
  }
  const std::string raw = c.RawUntilLast();
  if (final_left) *final_left = t.left_pulses;
  close(fd);
  assert_int_equal(sim.Stop(), 0);
  return raw;
}

void test_same_seed_same_bytes(void** state) {
  (void)state;
  int32_t left = 0;
  const std::string a = ScriptedRun("9", &left);
  const std::string b = ScriptedRun("9");
  const std::string c = ScriptedRun("10");
  size_t diff = 0;
  while (diff < a.size() && diff < c.size() && a[diff] == c[diff]) ++diff;
  std::printf(
      "seed 9: %zu bytes, identical on a second run: %s; seed 10 differs from byte %zu; "
      "left encoder %d\n",
      a.size(), a == b ? "yes" : "NO", diff, left);
  assert_true(a.size() > 150 * 46);
  assert_true(a == b);
  assert_true(a != c);
  assert_true(left > 500);  // the script really moved the robot
}

std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void test_duration_kidnap_and_faults(void** state) {
  (void)state;
  const std::string out = "/tmp/khep-simtest-kidnap-" + std::to_string(getpid());
  simtest::SimProcess sim;
  assert_true(sim.Start(
      g_sim, {"--world", "../tools/sim/worlds/box.yaml", "--fast", "--duration", "1.0", "--kidnap",
              "0.3:0.2,0.2,1.0", "--out", out, "--dead-sensor", "1", "--stuck-sensor", "6"}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  simtest::FrameClient c(fd);
  struct khep_frame f;
  struct khep_telemetry t = {};
  int n = 0;
  // A reading-only client: the sim runs to --duration and exits by itself.
  while (c.Next(&f, 3)) {
    if (f.id != KHEP_MSG_TELEMETRY) continue;
    assert_int_equal(khep_telemetry_unpack(&t, f.payload, f.len), 0);
    assert_int_equal(t.ir[1], 0);
    assert_int_equal(t.ir[6], 1023);
    ++n;
  }
  close(fd);
  assert_int_equal(sim.Wait(10), 0);
  std::printf("duration 1.0 s: %d TELEMETRY frames, last at %u ms\n", n, t.t_ms);
  assert_true(n >= 49 && n <= 51);
  const std::string ev = Slurp(out + "/events.log");
  std::printf("%s", ev.c_str());
  assert_non_null(std::strstr(ev.c_str(), "0.300 kidnap from_x=0.5000 from_y=0.4000"));
  assert_non_null(std::strstr(ev.c_str(), "to_x=0.2000 to_y=0.2000 to_theta=1.0000"));
  assert_non_null(std::strstr(ev.c_str(), "reason=duration"));
  // It never answered a TELEMETRY frame: every lockstep wait ran out, and
  // the end line counts them (a run that may not reproduce says so).
  const char* lt = std::strstr(ev.c_str(), "lockstep_timeouts=");
  assert_non_null(lt);
  const long timeouts = std::strtol(lt + std::strlen("lockstep_timeouts="), nullptr, 10);
  std::printf("lockstep_timeouts=%ld of %d frames\n", timeouts, n);
  assert_true(timeouts >= n - 2 && timeouts <= n);
  const std::string tum = Slurp(out + "/trajectory.tum");
  assert_non_null(std::strstr(tum.c_str(), "\n0.290 0.500000 0.400000 0 0 0 "));
  assert_non_null(std::strstr(tum.c_str(), "\n0.300 0.200000 0.200000 0 0 0 0.479426 0.877583\n"));
  assert_non_null(std::strstr(Slurp(out + "/params.yaml").c_str(), "ir_gain: ["));
  std::system(("rm -rf " + out).c_str());
}

int RunFor(std::vector<std::string> args) {
  simtest::SimProcess sim;
  assert_true(sim.Start(g_sim, std::move(args), false));
  return sim.Wait(20);
}

void test_exit_codes(void** state) {
  (void)state;
  assert_int_equal(RunFor({"--help"}), 0);
  assert_int_equal(RunFor({"--no-such-option"}), 2);
  assert_int_equal(RunFor({}), 2);  // --world is required
  assert_int_equal(RunFor({"--world", "sim/worlds/start_in_wall.yaml", "--link", "/tmp/khep-x"}),
                   2);
  assert_int_equal(RunFor({"--world", "sim/worlds/does_not_exist.yaml"}), 2);
  assert_int_equal(RunFor({"--world", "../tools/sim/worlds/box.yaml", "--kidnap", "1:1.5,0.2,0"}),
                   2);
  assert_int_equal(RunFor({"--world", "../tools/sim/worlds/box.yaml", "--kidnap", "nonsense"}), 2);
  assert_int_equal(RunFor({"--world", "../tools/sim/worlds/box.yaml", "--dead-sensor", "8"}), 2);
  assert_int_equal(RunFor({"--world", "../tools/sim/worlds/box.yaml", "--baud", "12345"}), 2);
  // A refused world never creates the link.
  struct stat st;
  assert_true(lstat("/tmp/khep-x", &st) != 0);
  // Real time with --duration ends by itself with 0 (nobody reading).
  assert_int_equal(RunFor({"--world", "../tools/sim/worlds/box.yaml", "--duration", "0.2"}), 0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s path/to/khep-sim\n", argv[0]);
    return 2;
  }
  g_sim = argv[1];
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_seed_same_bytes),
      cmocka_unit_test(test_duration_kidnap_and_faults),
      cmocka_unit_test(test_exit_codes),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
