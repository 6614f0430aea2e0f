// khep-sim's link faults (khep/sim/link_faults.hpp) without a pty: the
// SPEC grammar and its refusals, the UART model at equal and at mismatched
// rates, and the seeded streams (the same seed, the same damage).
#include <string>
#include <vector>

#include "khep/sim/link_faults.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::sim::FormatLinkFaults;
using khep::sim::LinkFaults;
using khep::sim::LinkFaultSpec;
using khep::sim::ParseLinkFaults;
using khep::sim::UartResampler;

void test_spec_parses_every_field(void** state) {
  (void)state;
  LinkFaultSpec s;
  const std::string spec =
      "drop=0.001,flip=1e-05,garbage=64B/10s,silent=3s@60s,silent=500ms@90s,replug=2s@120s,"
      "baud=57600";
  assert_string_equal(ParseLinkFaults(spec, &s).c_str(), "");
  assert_true(s.drop == 0.001 && s.flip == 1e-5);
  assert_int_equal(s.garbage_bytes, 64);
  assert_int_equal(s.garbage_every_ms, 10000);
  assert_int_equal(s.silent.size(), 2);
  assert_int_equal(s.silent[1].at_ms, 90000);
  assert_int_equal(s.silent[1].for_ms, 500);
  assert_int_equal(s.replug[0].at_ms, 120000);
  assert_int_equal(s.robot_baud, 57600);
  assert_string_equal(FormatLinkFaults(s).c_str(), spec.c_str());
  assert_string_equal(ParseLinkFaults("garbage=flood", &s).c_str(), "");
  assert_true(s.flood && s.any());
}

void test_spec_refusals_name_field_and_unit(void** state) {
  (void)state;
  struct {
    const char* spec;
    const char* words;
  } bad[] = {
      {"drop=1.5", "drop: expected a probability per byte in [0, 1]"},
      {"flip=often", "flip: expected a probability per bit"},
      {"garbage=64/10s", "garbage: expected BYTES/PERIOD with units"},
      {"garbage=64B/0s", "a period above 0 ms"},
      {"silent=3@60s", "silent: expected DURATION@TIME with units"},
      {"replug=0s@5s", "replug: the duration must be above 0 ms"},
      {"baud=12", "baud: expected the robot's UART rate in bit/s"},
      {"drop=0.1,drop=0.2", "drop: given twice"},
      {"loss=0.1", "unknown field 'loss'"},
      {"drop", "expected KEY=VALUE"},
      {"drop=0.1,", "trailing ','"},
      {"", "empty"},
      {"garbage=flood,drop=0.1", "garbage=flood replaces"},
  };
  for (const auto& b : bad) {
    LinkFaultSpec s;
    const std::string e = ParseLinkFaults(b.spec, &s);
    if (e.find(b.words) == std::string::npos) {
      fail_msg("'%s': got '%s', want it to say '%s'", b.spec, e.c_str(), b.words);
    }
  }
}

std::vector<uint8_t> Pattern(size_t n) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; i++) v[i] = static_cast<uint8_t>(i * 37u + 11u);
  return v;
}

// Sends bytes through a resampler at the line's pace (baud / 11 a second,
// as the simulator's UART does), then idles; returns what was decoded.
std::vector<uint8_t> Through(UartResampler* u, int tx_baud, const std::vector<uint8_t>& in,
                             uint64_t* framing) {
  std::vector<uint8_t> out;
  uint64_t acc = 0;
  size_t next = 0;
  int idle_ms = 0;  // after the last byte, until its stop bits are out
  for (int ms = 0; ms < 20000 && idle_ms < 10; ms++) {
    if (next == in.size()) idle_ms++;
    acc += static_cast<uint64_t>(tx_baud);
    size_t n = static_cast<size_t>(acc / 11000u);
    acc -= n * 11000u;
    std::vector<uint8_t> now;
    for (; n > 0 && next < in.size(); n--) now.push_back(in[next++]);
    u->Step(now, &out, framing);
  }
  return out;
}

void test_uart_at_equal_rates_is_exact(void** state) {
  (void)state;
  for (int baud : {9600, 57600, 115200}) {
    UartResampler u(baud, baud);
    uint64_t framing = 0;
    const std::vector<uint8_t> in = Pattern(3000);
    assert_true(Through(&u, baud, in, &framing) == in);
    assert_int_equal(framing, 0);
  }
}

void test_uart_at_other_rates_is_garbage(void** state) {
  (void)state;
  const std::vector<uint8_t> in = Pattern(3000);
  // The robot at half the host's rate: every byte arrives as two or more
  // wrong ones, many with a low stop bit.
  UartResampler slow(57600, 115200);
  uint64_t framing = 0;
  std::vector<uint8_t> out = Through(&slow, 57600, in, &framing);
  assert_true(out.size() > in.size());
  assert_true(framing > in.size() / 4);
  // Twice the host's rate: fewer bytes than sent, none of them right.
  UartResampler fast(230400, 115200);
  framing = 0;
  out = Through(&fast, 230400, in, &framing);
  assert_true(out.size() < in.size());
  size_t same = 0;
  for (size_t i = 0; i < out.size() && i < in.size(); i++) same += out[i] == in[i];
  assert_true(same < in.size() / 20);
  // 2 % off still reads (a UART samples mid-bit): the classic tolerance.
  UartResampler near(117500, 115200);
  framing = 0;
  assert_true(Through(&near, 117500, in, &framing) == in);
}

std::vector<uint8_t> Damaged(uint64_t seed) {
  LinkFaultSpec s;
  assert_string_equal(ParseLinkFaults("drop=0.01,flip=0.001,garbage=16B/100ms", &s).c_str(), "");
  LinkFaults f(s, seed, 115200);
  std::vector<uint8_t> out;
  const std::vector<uint8_t> in = Pattern(10);
  for (uint64_t t = 0; t < 5000; t++) f.ToHost(t, in, 10, &out);
  const auto& c = f.counts();
  // 50000 bytes: 1 % dropped, 0.1 % of 400000 bits flipped (about).
  assert_in_range(c.dropped_bytes, 350, 650);
  assert_in_range(c.flipped_bits, 250, 550);
  assert_int_equal(c.garbage_bytes, 49 * 16);  // at 100, 200, ... 4900 ms
  return out;
}

void test_faults_follow_the_seed(void** state) {
  (void)state;
  const std::vector<uint8_t> a = Damaged(7), b = Damaged(7), c = Damaged(8);
  assert_true(a == b);
  assert_true(a != c);
}

void test_silence_and_unplug_windows(void** state) {
  (void)state;
  LinkFaultSpec s;
  assert_string_equal(ParseLinkFaults("silent=100ms@1s,replug=2s@3s", &s).c_str(), "");
  LinkFaults f(s, 1, 115200);
  assert_false(f.Silent(999));
  assert_true(f.Silent(1000) && f.Silent(1099));
  assert_false(f.Silent(1100));
  assert_true(f.Unplugged(3000) && f.Unplugged(4999));
  assert_false(f.Unplugged(5000));
  std::vector<uint8_t> out;
  f.ToHost(1050, Pattern(10), 10, &out);
  assert_true(out.empty());
  assert_int_equal(f.counts().silenced_bytes, 10);
  std::vector<uint8_t> to_robot;
  f.ToRobot(1050, Pattern(10), &to_robot);  // the robot still hears the host
  assert_int_equal(to_robot.size(), 10);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_spec_parses_every_field),
      cmocka_unit_test(test_spec_refusals_name_field_and_unit),
      cmocka_unit_test(test_uart_at_equal_rates_is_exact),
      cmocka_unit_test(test_uart_at_other_rates_is_garbage),
      cmocka_unit_test(test_faults_follow_the_seed),
      cmocka_unit_test(test_silence_and_unplug_windows),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
