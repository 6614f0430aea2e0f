// The stock K-Team ASCII protocol over the real pty of a khep-sim process,
// driven by a raw termios client: banner, N, H, D, pipelined commands
// answered in order, CR or LF, the error line, and a real-time session.

#include <cstdlib>
#include <sstream>

#include "sim_session.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

const char* g_sim = nullptr;
const char kWorld[] = "../tools/sim/worlds/box.yaml";

// Read one CR LF terminated line (without CR LF) from fd into *line.
bool Line(int fd, std::string* buf, std::string* line, double timeout_s = 5) {
  if (!simtest::ReadUntil(fd, buf, "\r\n", timeout_s)) return false;
  const size_t e = buf->find("\r\n");
  *line = buf->substr(0, e);
  buf->erase(0, e + 2);
  return true;
}

std::vector<long> Values(const std::string& line) {
  std::vector<long> v;
  std::stringstream s(line.substr(1));
  std::string tok;
  while (std::getline(s, tok, ','))
    if (!tok.empty()) v.push_back(std::strtol(tok.c_str(), nullptr, 10));
  return v;
}

std::string Ask(int fd, std::string* buf, const char* cmd) {
  assert_true(simtest::WriteAll(fd, cmd, std::strlen(cmd)));
  std::string line;
  assert_true(Line(fd, buf, &line));
  std::printf(
      "  %-12s -> %s\n",
      cmd[std::strlen(cmd) - 1] == '\n' ? std::string(cmd, std::strlen(cmd) - 1).c_str() : cmd,
      line.c_str());
  return line;
}

void test_stock_session_fast(void** state) {
  (void)state;
  simtest::SimProcess sim;
  assert_true(
      sim.Start(g_sim, {"--world", kWorld, "--protocol", "stock", "--fast", "--seed", "3"}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  std::string buf, line;
  assert_true(simtest::ReadUntil(fd, &buf, "Serial Communication Protocol\r\n", 5));
  assert_non_null(std::strstr(buf.c_str(), "KHEPERA"));
  buf.erase(0, buf.find("Protocol\r\n") + 10);

  line = Ask(fd, &buf, "N\n");
  assert_true(line.rfind("n,", 0) == 0);
  std::vector<long> v = Values(line);
  assert_int_equal(v.size(), 8);
  for (long x : v) assert_true(x >= 0 && x <= 1023);
  // CR alone terminates too.
  line = Ask(fd, &buf, "H\r");
  assert_string_equal(line.c_str(), "h,0,0");
  line = Ask(fd, &buf, "B\n");
  assert_true(line.rfind("b,", 0) == 0);

  // Pipelined: all sent before any reply is read; answered in order.
  const char pipe[] = "B\nH\nN\nE\nK\nZ\nO\nL,0,1\n";
  assert_true(simtest::WriteAll(fd, pipe, sizeof(pipe) - 1));
  const char* expect[] = {"b,", "h,", "n,", "e,", "k,", "Command not found", "o,", "l"};
  for (const char* e : expect) {
    assert_true(Line(fd, &buf, &line));
    std::printf("  pipelined    -> %s\n", line.c_str());
    assert_true(line.rfind(e, 0) == 0);
  }
  assert_int_equal(Values(line.substr(0)).size(), 0);

  // CR LF terminated command: one reply (the empty line is ignored).
  line = Ask(fd, &buf, "D,10,10\r\n");
  assert_string_equal(line.c_str(), "d");
  // Idle: the sim runs on for its 100 ms idle window, then waits.
  std::string extra;
  simtest::ReadFor(fd, &extra, 0.3);
  assert_true(extra.empty());
  line = Ask(fd, &buf, "H\n");
  v = Values(line);
  assert_int_equal(v.size(), 2);
  assert_true(v[0] > 40 && v[0] < 130);
  assert_int_equal(v[0], v[1]);  // encoders count wheel rotation, no slip
  line = Ask(fd, &buf, "E\n");
  v = Values(line);
  // Pulses counted in the last 10 ms: 10 commanded, quantised.
  assert_true(v[0] >= 9 && v[0] <= 11 && v[1] >= 9 && v[1] <= 11);

  // Preset and read back.
  // Stop, and let two idle windows pass (the wheels settle in about 160 ms).
  line = Ask(fd, &buf, "D,0,0\n");
  simtest::ReadFor(fd, &extra, 0.2);
  line = Ask(fd, &buf, "K\n");
  simtest::ReadFor(fd, &extra, 0.2);
  line = Ask(fd, &buf, "G,100,-100\n");
  assert_string_equal(line.c_str(), "g");
  line = Ask(fd, &buf, "H\n");
  assert_string_equal(line.c_str(), "h,100,-100");
  // Bad arguments get the error line, not a reply.
  line = Ask(fd, &buf, "D,5\n");
  assert_string_equal(line.c_str(), "Command not found");
  line = Ask(fd, &buf, "K\n");
  assert_int_equal(Values(line).size(), 6);
  close(fd);
  assert_int_equal(sim.Stop(), 0);
}

void test_stock_session_real_time(void** state) {
  (void)state;
  simtest::SimProcess sim;
  assert_true(sim.Start(g_sim, {"--world", kWorld, "--protocol", "stock"}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  std::string buf, line;
  assert_true(simtest::ReadUntil(fd, &buf, "Serial Communication Protocol\r\n", 5));
  buf.clear();
  line = Ask(fd, &buf, "N\n");
  assert_int_equal(Values(line).size(), 8);
  line = Ask(fd, &buf, "D,-5,5\n");
  usleep(200000);
  line = Ask(fd, &buf, "H\n");
  {
    const std::vector<long> v = Values(line);
    assert_true(v[0] < 0 && v[1] > 0);
  }
  close(fd);
  assert_int_equal(sim.Stop(), 0);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s path/to/khep-sim\n", argv[0]);
    return 2;
  }
  g_sim = argv[1];
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stock_session_fast),
      cmocka_unit_test(test_stock_session_real_time),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
