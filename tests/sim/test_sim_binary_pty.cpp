// The binary protocol over the real pty of a khep-sim process running the
// firmware core: HELLO and INFO, telemetry at 50 Hz of sim time, SET_SPEED
// moves the robot (encoders and ground truth), the link watchdog stops it
// when the client goes silent.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "sim_session.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

const char* g_sim = nullptr;
const char kWorld[] = "../tools/sim/worlds/box.yaml";

struct khep_telemetry Telemetry(const struct khep_frame& f) {
  struct khep_telemetry t;
  assert_int_equal(khep_telemetry_unpack(&t, f.payload, f.len), 0);
  return t;
}

void test_binary_session(void** state) {
  (void)state;
  const std::string out = "/tmp/khep-simtest-binary-" + std::to_string(getpid());
  simtest::SimProcess sim;
  assert_true(sim.Start(g_sim, {"--world", kWorld, "--fast", "--seed", "5", "--out", out}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  simtest::FrameClient c(fd);
  struct khep_frame f;

  // Boot: HELLO then INFO, from the firmware core on the sim board.
  assert_true(c.NextOf(KHEP_MSG_HELLO, &f, 5));
  struct khep_hello h;
  assert_int_equal(khep_hello_unpack(&h, f.payload, f.len), 0);
  assert_int_equal(h.proto_version, KHEP_PROTO_VERSION);
  assert_int_equal(h.schema_hash, KHEP_SCHEMA_HASH);
  assert_int_equal(h.board, KHEP_BOARD_SIM);
  assert_int_equal(h.boot_reason, KHEP_BOOT_POWER_ON);
  assert_true(c.NextOf(KHEP_MSG_INFO, &f, 5));
  // HELLO on request.
  assert_true(c.Request(KHEP_REQUEST_HELLO));
  assert_true(c.NextOf(KHEP_MSG_HELLO, &f, 5));
  assert_int_equal(khep_hello_unpack(&h, f.payload, f.len), 0);
  assert_int_equal(h.boot_reason, KHEP_BOOT_REQUEST);

  // Drive: answer every TELEMETRY with SET_SPEED (lockstep), 50 frames.
  std::vector<struct khep_telemetry> tel;
  int ambient = 0;
  while (tel.size() < 50) {
    assert_true(c.Next(&f, 5));
    if (f.id == KHEP_MSG_AMBIENT) ++ambient;
    if (f.id != KHEP_MSG_TELEMETRY) continue;
    tel.push_back(Telemetry(f));
    assert_true(c.SetSpeed(20, 20));
  }
  for (size_t i = 1; i < tel.size(); ++i) assert_int_equal(tel[i].t_ms - tel[i - 1].t_ms, 20);
  const double span_s = (tel.back().t_ms - tel.front().t_ms) / 1000.0;
  std::printf("telemetry: %zu frames over %.2f s of sim time = %.1f Hz; %d AMBIENT\n", tel.size(),
              span_s, (tel.size() - 1) / span_s, ambient);
  assert_true(ambient >= 9 && ambient <= 11);  // every 5th TELEMETRY
  const int32_t moved = tel.back().left_pulses - tel.front().left_pulses;
  std::printf("SET_SPEED 20: encoders %d -> %d pulses in %.2f s (%.0f pulses/s, 2000 commanded)\n",
              tel.front().left_pulses, tel.back().left_pulses, span_s, moved / span_s);
  assert_true(moved > 1500 && moved < 2000);
  assert_true(tel.back().x_um > 100000);  // firmware odometry saw it too
  assert_true((tel.back().status & KHEP_STATUS_MOVING) != 0);

  // Silence: keep reading, send nothing. The watchdog (500 ms) stops it.
  const uint32_t last_cmd_ms = tel.back().t_ms;
  uint32_t fault_ms = 0;
  struct khep_telemetry last = tel.back();
  std::vector<struct khep_telemetry> after;
  while (after.empty() || after.back().t_ms < last_cmd_ms + 1200) {
    assert_true(c.Next(&f, 5));
    if (f.id == KHEP_MSG_FAULT) {
      struct khep_fault fa = {};
      assert_int_equal(khep_fault_unpack(&fa, f.payload, f.len), 0);
      assert_int_equal(fa.code, KHEP_FAULT_WATCHDOG);
      fault_ms = fa.t_ms;
    }
    if (f.id == KHEP_MSG_TELEMETRY) after.push_back(Telemetry(f));
  }
  std::printf("watchdog: last command at %u ms, FAULT at %u ms (+%u)\n", last_cmd_ms, fault_ms,
              fault_ms - last_cmd_ms);
  assert_true(fault_ms >= last_cmd_ms + 500 && fault_ms <= last_cmd_ms + 540);
  last = after.back();
  assert_true((last.status & KHEP_STATUS_WATCHDOG) != 0);
  // Stopped: no encoder motion over the last 300 ms.
  const struct khep_telemetry& before = after[after.size() - 16];
  assert_int_equal(last.left_pulses, before.left_pulses);
  assert_int_equal(last.right_pulses, before.right_pulses);
  close(fd);
  assert_int_equal(sim.Stop(), 0);

  // Ground truth: the robot went forward along +x from (0.5, 0.4).
  std::ifstream tum(out + "/trajectory.tum");
  std::string line, lastline;
  while (std::getline(tum, line))
    if (!line.empty() && line[0] != '#') lastline = line;
  double t, x, y;
  assert_int_equal(std::sscanf(lastline.c_str(), "%lf %lf %lf", &t, &x, &y), 3);
  std::printf("ground truth: t %.2f s, x %.4f m (odometry %.4f m)\n", t, x, last.x_um / 1e6);
  assert_true(x > 0.5 + 0.12 && x < 0.5 + 0.25);
  std::ifstream ev(out + "/events.log");
  std::stringstream evs;
  evs << ev.rdbuf();
  assert_non_null(std::strstr(evs.str().c_str(), " start "));
  assert_non_null(std::strstr(evs.str().c_str(), " end "));
  std::system(("rm -rf " + out).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s path/to/khep-sim\n", argv[0]);
    return 2;
  }
  g_sim = argv[1];
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_binary_session),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
