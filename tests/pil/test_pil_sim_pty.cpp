// Processor in the loop through the real programs over real pseudo-terminals:
// khep-flash downloading the robot image into khep-sim's emulated ROM (RAM
// and flash routes), corrupted images refused before sending and, forced,
// reported by the emulated loader; the downloaded image answering HELLO and
// streaming TELEMETRY as the firmware core in the simulator does; khepd
// driving the downloaded image; the firmware's SELF_TEST on `khep-sim
// --image`; an unknown kernel call stopping the emulation.
//
// Every simulator runs in --fast mode, so each test takes wall time in the
// order of a second (the 29 KB download is 2.8 s of sim time at 115200).
//
// Arguments: khep-sim khep-flash khep-firmware.s37 [khepd]

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "khep/proto.h"
#include "khep/srec.hpp"
#include "pil_asm.hpp"
#include "sim_session.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

const char* g_sim = nullptr;
const char* g_flash = nullptr;
const char* g_image = nullptr;
const char* g_khepd = nullptr;  // may be empty: khepd not built
const char kWorld[] = "../tools/sim/worlds/box.yaml";

std::string TmpPath(const std::string& what) {
  static int n = 0;
  return "/tmp/khep-piltest-" + std::to_string(getpid()) + "-" + std::to_string(n++) + "-" + what;
}

std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  assert_true(f.good());
}

bool Contains(const std::string& s, const std::string& needle) {
  return s.find(needle) != std::string::npos;
}

// Run a program to its end (at most timeout_s), stdout + stderr into *out.
// Returns its exit code, or -1 on a timeout (it is killed).
int RunTool(const std::vector<std::string>& argv, double timeout_s, std::string* out) {
  const std::string log = TmpPath("tool.log");
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  int code = -1;
  const double end = simtest::NowS() + timeout_s;
  for (;;) {
    int status;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      break;
    }
    if (simtest::NowS() > end) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      break;
    }
    usleep(5000);
  }
  *out = ReadText(log);
  unlink(log.c_str());
  std::printf("  $ %s", argv[0].substr(argv[0].rfind('/') + 1).c_str());
  for (size_t i = 1; i < argv.size(); ++i) std::printf(" %s", argv[i].c_str());
  std::printf("  -> exit %d\n", code);
  return code;
}

// A stock-protocol simulator (ROM + letter commands) with its log captured.
struct StockSim {
  explicit StockSim(std::vector<std::string> extra = {}, bool fast = true) {
    log = TmpPath("sim.log");
    sim.set_log(log);
    std::vector<std::string> args = {"--world", kWorld, "--protocol", "stock", "--seed", "5"};
    if (fast) args.push_back("--fast");
    args.insert(args.end(), extra.begin(), extra.end());
    assert_true(sim.Start(g_sim, args));
  }
  ~StockSim() { unlink(log.c_str()); }
  // Stop it; returns its log.
  std::string Stop() {
    assert_int_equal(sim.Stop(), 0);
    return ReadText(log);
  }
  simtest::SimProcess sim;
  std::string log;
};

int Flash(const std::string& port, std::vector<std::string> extra, std::string* out,
          const std::string& image = std::string()) {
  std::vector<std::string> argv = {
      g_flash, image.empty() ? g_image : image, "--port", port, "--progress", "lines"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const int code = RunTool(argv, 60, out);
  return code;
}

// The khep frames a client sees for sim_ms of firmware time after asking
// for HELLO (fd: an open link).
struct Stream {
  std::vector<khep_frame> frames;
  std::vector<khep_telemetry> telemetry;
  int hellos = 0, ambient = 0;
  khep_hello hello{};
};

Stream Collect(int fd, size_t telemetry_frames) {
  simtest::FrameClient c(fd);
  Stream s;
  assert_true(c.Request(KHEP_REQUEST_HELLO));
  khep_frame f;
  while (s.telemetry.size() < telemetry_frames && c.Next(&f, 5)) {
    s.frames.push_back(f);
    if (f.id == KHEP_MSG_HELLO) {
      assert_int_equal(khep_hello_unpack(&s.hello, f.payload, f.len), 0);
      s.hellos++;
    } else if (f.id == KHEP_MSG_TELEMETRY && s.hellos > 0) {
      khep_telemetry m{};
      assert_int_equal(f.len, KHEP_TELEMETRY_LEN);
      assert_int_equal(khep_telemetry_unpack(&m, f.payload, f.len), 0);
      s.telemetry.push_back(m);
    } else if (f.id == KHEP_MSG_AMBIENT && s.hellos > 0) {
      assert_int_equal(f.len, KHEP_AMBIENT_LEN);
      s.ambient++;
    }
  }
  assert_int_equal(s.telemetry.size(), telemetry_frames);
  return s;
}

// TELEMETRY every 20 ms of firmware time, AMBIENT every fifth period.
void CheckRate(const Stream& s, const char* who) {
  for (size_t i = 1; i < s.telemetry.size(); ++i)
    assert_int_equal(s.telemetry[i].t_ms - s.telemetry[i - 1].t_ms, 20);
  const int expect_amb = static_cast<int>(s.telemetry.size() / 5);
  assert_true(s.ambient >= expect_amb - 1 && s.ambient <= expect_amb + 1);
  std::printf("  %s: HELLO board %u, %zu TELEMETRY t_ms %u..%u (every 20 ms), %d AMBIENT\n", who,
              s.hello.board, s.telemetry.size(), s.telemetry.front().t_ms, s.telemetry.back().t_ms,
              s.ambient);
}

// The first frames a silent client reads (fast mode: a pure function of
// the seed), up to and including the count-th TELEMETRY.
std::vector<khep_frame> SilentStream(const std::vector<std::string>& extra, size_t count) {
  simtest::SimProcess sim;
  std::vector<std::string> args = {"--world", kWorld, "--fast", "--seed", "5"};
  args.insert(args.end(), extra.begin(), extra.end());
  assert_true(sim.Start(g_sim, args));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  simtest::FrameClient c(fd);
  std::vector<khep_frame> v;
  size_t telemetry = 0;
  khep_frame f;
  while (telemetry < count && c.Next(&f, 5)) {
    v.push_back(f);
    telemetry += f.id == KHEP_MSG_TELEMETRY;
  }
  close(fd);
  assert_int_equal(sim.Stop(), 0);
  assert_int_equal(telemetry, count);
  return v;
}

// ---- tests ----

// `khep-sim --image` against the firmware core in the simulator, same world
// and seed: the same frames byte for byte, but for HELLO's board.
void test_image_stream_equals_core(void** state) {
  (void)state;
  const std::vector<khep_frame> core = SilentStream({}, 50);
  const std::vector<khep_frame> pil = SilentStream({"--image", g_image}, 50);
  assert_int_equal(core.size(), pil.size());
  size_t same = 0;
  for (size_t i = 0; i < core.size(); ++i) {
    assert_int_equal(core[i].id, pil[i].id);
    assert_int_equal(core[i].len, pil[i].len);
    if (core[i].id == KHEP_MSG_HELLO) {
      khep_hello a{}, b{};
      assert_int_equal(khep_hello_unpack(&a, core[i].payload, core[i].len), 0);
      assert_int_equal(khep_hello_unpack(&b, pil[i].payload, pil[i].len), 0);
      assert_int_equal(a.board, KHEP_BOARD_SIM);
      assert_int_equal(b.board, KHEP_BOARD_KHEPERA2);
      assert_int_equal(a.proto_version, b.proto_version);
      assert_int_equal(a.fw_version, b.fw_version);
      assert_int_equal(a.boot_reason, b.boot_reason);
      assert_int_equal(a.schema_hash, b.schema_hash);
      continue;
    }
    assert_memory_equal(core[i].payload, pil[i].payload, core[i].len);
    ++same;
  }
  std::printf("  %zu frames, %zu identical payloads (all but HELLO's board)\n", core.size(), same);
}

// RAM route: run sloader, records, "S: download terminated", the program
// starts; khep-flash --attach decodes its HELLO; a new client then gets
// HELLO and TELEMETRY exactly as from the firmware core in the simulator.
void test_flash_ram_route_then_hello_and_telemetry(void** state) {
  (void)state;
  Stream core;
  {
    simtest::SimProcess sim;
    assert_true(sim.Start(g_sim, {"--world", kWorld, "--fast", "--seed", "5"}));
    const int fd = simtest::OpenRaw(sim.link());
    assert_true(fd >= 0);
    core = Collect(fd, 50);
    close(fd);
    assert_int_equal(sim.Stop(), 0);
  }
  CheckRate(core, "firmware core in the sim");
  assert_int_equal(core.hello.board, KHEP_BOARD_SIM);

  StockSim s;
  std::string out;
  assert_int_equal(Flash(s.sim.link(), {"--attach", "0.5", "--expect-hello"}, &out), 0);
  assert_true(Contains(out, "robot: S: download terminated"));
  assert_true(Contains(out, "HELLO protocol 1"));
  assert_true(Contains(out, "board khepera2"));
  const int fd = simtest::OpenRaw(s.sim.link());
  assert_true(fd >= 0);
  const Stream pil = Collect(fd, 50);
  close(fd);
  CheckRate(pil, "downloaded image");
  assert_int_equal(pil.hello.board, KHEP_BOARD_KHEPERA2);
  assert_int_equal(pil.hello.boot_reason, KHEP_BOOT_REQUEST);
  assert_int_equal(pil.hello.proto_version, core.hello.proto_version);
  assert_int_equal(pil.hello.fw_version, core.hello.fw_version);
  assert_int_equal(pil.hello.schema_hash, core.hello.schema_hash);
  const std::string log = s.Stop();
  assert_true(Contains(log, "downloaded program started at"));
}

// What a robot owner runs first: download, then the self-test, in one
// khep-flash call. Real time (the self-test pauses with nothing on the
// line, which --fast would take for an idle client). Every KTEST line is
// named from kbios_codes.h with its confidence; none FAILED; DONE counts
// the lines; the GUESSED codes that answered are pointed out.
void test_flash_then_self_test(void** state) {
  (void)state;
  std::string out;
  // Usage first: the self-test needs --attach (nothing is sent).
  assert_int_equal(Flash("/nonexistent", {"--self-test", "3"}, &out), 2);
  assert_true(Contains(out, "--self-test needs --attach"));

  StockSim s({}, /*fast=*/false);
  assert_int_equal(Flash(s.sim.link(), {"--attach", "20", "--self-test", "3"}, &out), 0);
  std::printf("%s", out.c_str());
  assert_true(Contains(out, "sent SELF_TEST flags 3"));
  assert_true(Contains(out, "KTEST trap #0 0x13 tim_suspend_task       CONFIRMED OK"));
  assert_true(Contains(out, "KTEST trap #0 0x17 tim_get_ticcount       GUESSED   OK"));
  assert_true(Contains(out, "KTEST trap #0 0x33 mot_get_position       GUESSED   OK"));
  assert_true(Contains(out, "KTEST trap #6 0x00 com_reset              CONFIRMED OK"));
  assert_true(Contains(out, "KTEST DONE: "));
  assert_true(Contains(out, " SKIPPED, 0 FAILED; "));
  assert_true(Contains(out, "line(s) from GUESSED codes: check them by hand"));
  assert_false(Contains(out, "(not in kbios_codes.h)"));
  s.Stop();
}

// Flash route: sfill, records, flash E, flash W, run user-flash.
void test_flash_route(void** state) {
  (void)state;
  StockSim s;
  std::string out;
  assert_int_equal(
      Flash(s.sim.link(), {"--flash", "--flash-step-ms", "50", "--attach", "0.5", "--expect-hello"},
            &out),
      0);
  assert_true(Contains(out, "HELLO protocol 1"));
  const int fd = simtest::OpenRaw(s.sim.link());
  assert_true(fd >= 0);
  const Stream pil = Collect(fd, 10);
  close(fd);
  CheckRate(pil, "image from flash");
  assert_int_equal(pil.hello.board, KHEP_BOARD_KHEPERA2);
  const std::string log = s.Stop();
  assert_true(Contains(log, "downloaded program started at"));
}

struct Corruption {
  const char* name;
  std::string text;     // the corrupted file
  const char* refusal;  // in khep-flash's message without --force
  const char* loader;   // what khep-flash reports with --force
};

std::vector<Corruption> Corruptions() {
  const std::string file = ReadText(g_image);
  std::vector<std::string> lines;
  std::stringstream ss(file);
  for (std::string l; std::getline(ss, l);) {
    if (!l.empty() && l.back() == '\r') l.pop_back();  // objcopy writes CR LF
    lines.push_back(l);
  }
  assert_true(lines.size() > 10);
  assert_true(lines[2].rfind("S3", 0) == 0);
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& l : v) s += l + "\n";
    return s;
  };
  std::vector<Corruption> c;
  {  // line 3: the checksum's last digit changed
    std::vector<std::string> v = lines;
    char& d = v[2].back();
    d = d == '0' ? '1' : '0';
    c.push_back({"bad checksum", join(v), "line 3", "robot: S: wrong checksum"});
  }
  {  // line 3 moved to 0x200000 (outside user RAM), checksum recomputed
    std::vector<std::string> v = lines;
    const khep::srec::ParseResult r = khep::srec::ParseLine(v[2]);
    assert_true(r.ok());
    v[2] = khep::srec::FormatRecord(3, 0x200000, r.record.data.data(), r.record.data.size());
    c.push_back({"address out of range", join(v), "line 3", "robot: S: out of memory"});
  }
  {  // a header and 8 data records, no end record
    std::vector<std::string> v(lines.begin(), lines.begin() + 9);
    c.push_back({"missing end record", join(v), "end record", "no end of download"});
  }
  return c;
}

void test_corrupted_images(void** state) {
  (void)state;
  for (const Corruption& c : Corruptions()) {
    std::printf("  %s\n", c.name);
    const std::string path = TmpPath("bad.s37");
    WriteText(path, c.text);
    {  // refused before anything is sent
      StockSim s;
      std::string out;
      assert_int_equal(Flash(s.sim.link(), {}, &out, path), 2);
      std::printf("    %s", out.c_str());
      assert_true(Contains(out, c.refusal));
      const std::string log = s.Stop();
      assert_true(Contains(log, "bytes_in=0 "));
    }
    {  // forced: the emulated loader's verdict, and no program starts
      StockSim s;
      std::string out;
      assert_int_equal(Flash(s.sim.link(), {"--force", "--end-timeout-ms", "500"}, &out, path), 1);
      assert_true(Contains(out, c.loader));
      const std::string log = s.Stop();
      assert_false(Contains(log, "downloaded program started"));
      std::printf("    forced: %s\n", c.loader);
    }
    unlink(path.c_str());
  }
}

// Real time at 38400 baud: khep-flash's writes end long before the line
// has carried them (the pty takes about 20 KB), so its wait for the end of
// the download must count from the line time, not from the last write.
// A 4.5 KB image, about 13 KB of records: 3.8 s on the line, more than the
// 4096-byte drain allowance (1.2 s) plus the 1.5 s end timeout, which is
// the margin left for a slow simulator.
void test_real_time_download_waits_for_the_line(void** state) {
  (void)state;
  khep::pil::testing::Asm a = khep::pil::testing::EchoPlusOne();
  while (a.b.size() < 4500) a.w(0x4E71);  // nop padding after the loop
  const std::string path = TmpPath("echo.s37");
  std::string text;
  for (const std::string& l : khep::srec::WriteImage(a.image())) text += l + "\n";
  WriteText(path, text);
  const double line_s = khep::srec::DownloadSeconds(text.size(), 38400);
  std::printf("  %zu characters: %.1f s at 38400\n", text.size(), line_s);
  assert_true(line_s > 4096 * 11.0 / 38400 + 1.5 + 0.5);
  simtest::SimProcess sim;
  const std::string log = TmpPath("sim.log");
  sim.set_log(log);
  assert_true(sim.Start(g_sim, {"--world", kWorld, "--protocol", "stock", "--baud", "38400"}));
  std::string out;
  assert_int_equal(Flash(sim.link(), {"--baud", "38400", "--end-timeout-ms", "1500"}, &out, path),
                   0);
  if (!Contains(out, "robot: S: download terminated")) std::printf("%s", out.c_str());
  assert_true(Contains(out, "robot: S: download terminated"));
  assert_int_equal(sim.Stop(), 0);
  assert_true(Contains(ReadText(log), "downloaded program started at"));
  unlink(log.c_str());
  unlink(path.c_str());
}

// The acceptance path of issue 6: khep-flash downloads into the sim's ROM,
// then khepd talks to the program and drives the robot.
void test_khepd_drives_the_downloaded_image(void** state) {
  (void)state;
  if (g_khepd == nullptr || g_khepd[0] == '\0') {
    fail_msg("no khepd given (fourth argument): this build did not make khepd");
  }
  const std::string gt = TmpPath("gt");
  StockSim s({"--out", gt});
  std::string out;
  assert_int_equal(Flash(s.sim.link(), {}, &out), 0);
  const std::string dir = TmpPath("khepd");
  assert_int_equal(RunTool({g_khepd, "run", "--port", s.sim.link(), "--duration", "2s", "--out",
                            dir, "--status", "off"},
                           60, &out),
                   0);
  (void)s.Stop();
  const std::string summary = ReadText(dir + "/summary.txt");
  const size_t at = summary.find("telemetry: ");
  assert_true(at != std::string::npos);
  const long telemetry = std::strtol(summary.c_str() + at + 11, nullptr, 10);
  // Frames the firmware sent that a loaded machine lost on the way (the
  // simulator runs in real time and drops what a full pty cannot take)
  // count by their sequence numbers: the firmware's rate is what is checked.
  const size_t gap_at = summary.find("rx_seq_gaps=");
  assert_true(gap_at != std::string::npos);
  const long lost = std::strtol(summary.c_str() + gap_at + 12, nullptr, 10);
  // The true trajectory: where the robot was when khepd started, and at the end.
  std::ifstream tum(gt + "/trajectory.tum");
  double t0 = -1, x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  for (std::string l; std::getline(tum, l);) {
    if (l.empty() || l[0] == '#') continue;
    double t, x, y;
    if (std::sscanf(l.c_str(), "%lf %lf %lf", &t, &x, &y) != 3) continue;
    if (t0 < 0) t0 = t, x0 = x, y0 = y;
    x1 = x;
    y1 = y;
  }
  const double moved_m = std::hypot(x1 - x0, y1 - y0);
  std::printf(
      "  khepd: %ld TELEMETRY (+ %ld lost) in 2 s of robot time; the true robot moved "
      "%.3f m\n",
      telemetry, lost, moved_m);
  assert_true(telemetry + lost >= 98 && telemetry + lost <= 102);  // 50 Hz
  assert_true(moved_m > 0.02);
  std::system(("rm -rf '" + gt + "' '" + dir + "'").c_str());
}

const char* KtestStatus(uint8_t s) {
  switch (s) {
    case KHEP_KTEST_OK:
      return "OK";
    case KHEP_KTEST_SKIPPED:
      return "SKIPPED";
    case KHEP_KTEST_FAILED:
      return "FAILED";
    case KHEP_KTEST_DONE:
      return "DONE";
    default:
      return "?";
  }
}

// SELF_TEST (motors and guessed codes) on `khep-sim --image`: one KTEST line per kernel
// call, none FAILED, then DONE with the number of lines.
void test_self_test_on_sim_image(void** state) {
  (void)state;
  simtest::SimProcess sim;
  // Real time: the report pauses (200 ms wheel twitch, 100 ms between the
  // two tim_get_ticcount calls) with nothing on the line, which --fast
  // would treat as an idle client.
  assert_true(sim.Start(g_sim, {"--world", kWorld, "--seed", "5", "--image", g_image}));
  const int fd = simtest::OpenRaw(sim.link());
  assert_true(fd >= 0);
  simtest::FrameClient c(fd);
  khep_frame f;
  assert_true(c.NextOf(KHEP_MSG_INFO, &f, 5));  // booted (bytes before are drained)
  // Every call, the wheel twitch and the guessed codes (bit 2 would dump
  // the IR block instead).
  khep_self_test m{KHEP_SELF_TEST_MOTORS | KHEP_SELF_TEST_GUESSED};
  uint8_t p[KHEP_SELF_TEST_LEN];
  assert_true(c.Send(KHEP_MSG_SELF_TEST, p, static_cast<uint8_t>(khep_self_test_pack(&m, p))));
  std::vector<khep_ktest> lines;
  bool acked = false;
  // The KTEST lines, then the ACK.
  while (!acked && c.Next(&f, 5)) {
    if (f.id == KHEP_MSG_ACK) acked = true;
    if (f.id != KHEP_MSG_KTEST) continue;
    khep_ktest k{};
    assert_int_equal(khep_ktest_unpack(&k, f.payload, f.len), 0);
    std::printf("    KTEST trap %3u fn 0x%04x %-7s result %d\n", k.trap, k.fn_code,
                KtestStatus(k.status), k.result);
    lines.push_back(k);
  }
  close(fd);
  assert_int_equal(sim.Stop(), 0);
  assert_true(acked);
  assert_true(lines.size() > 16);
  int ok = 0, skipped = 0;
  for (const khep_ktest& k : lines) {
    if (k.status == KHEP_KTEST_DONE) continue;
    if (k.status == KHEP_KTEST_FAILED)
      std::printf("  FAILED: trap %u fn 0x%04x result %d\n", k.trap, k.fn_code, k.result);
    assert_true(k.status == KHEP_KTEST_OK || k.status == KHEP_KTEST_SKIPPED);
    ok += k.status == KHEP_KTEST_OK;
    skipped += k.status == KHEP_KTEST_SKIPPED;
  }
  assert_int_equal(lines.back().status, KHEP_KTEST_DONE);
  assert_int_equal(lines.back().result, static_cast<int32_t>(lines.size() - 1));
  std::printf("  SELF_TEST flags 3: %zu KTEST lines (%d OK, %d SKIPPED), last %s\n", lines.size(),
              ok, skipped, KtestStatus(lines.back().status));
}

// --image with a program that makes an unknown kernel call: the emulation
// stops with the code and the PC, khep-sim exits 1. A bad file: exit 2.
void test_unknown_trap_stops_the_sim(void** state) {
  (void)state;
  khep::pil::testing::Asm a;
  a.suspend(1);  // one pass, so the call comes at 1 ms
  char trap_pc[32];
  std::snprintf(trap_pc, sizeof(trap_pc), "at PC 0x%08X", static_cast<unsigned>(a.here()));
  a.trap(0, 0x00EE);  // not in kbios_codes.h
  a.suspend(1);
  const std::string path = TmpPath("trap.s37");
  std::string text;
  for (const std::string& l : khep::srec::WriteImage(a.image())) text += l + "\n";
  WriteText(path, text);
  std::string out;
  assert_int_equal(RunTool({g_sim, "--world", kWorld, "--fast", "--image", path}, 20, &out), 1);
  std::printf("    %s", out.c_str());
  assert_true(Contains(out, std::string("unknown BIOS call: trap #0 code 0x00EE ") + trap_pc));
  assert_true(Contains(out, "reason=robot_code"));

  WriteText(path, text.substr(0, text.size() / 2));  // cut mid-file
  assert_int_equal(RunTool({g_sim, "--world", kWorld, "--fast", "--image", path}, 20, &out), 2);
  std::printf("    %s", out.c_str());
  assert_true(Contains(out, "khep-sim: --image: " + path + ": line "));
  unlink(path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s khep-sim khep-flash khep-firmware.s37 [khepd]\n", argv[0]);
    return 2;
  }
  g_sim = argv[1];
  g_flash = argv[2];
  g_image = argv[3];
  g_khepd = argc > 4 ? argv[4] : "";
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_image_stream_equals_core),
      cmocka_unit_test(test_flash_ram_route_then_hello_and_telemetry),
      cmocka_unit_test(test_flash_then_self_test),
      cmocka_unit_test(test_flash_route),
      cmocka_unit_test(test_corrupted_images),
      cmocka_unit_test(test_real_time_download_waits_for_the_line),
      cmocka_unit_test(test_khepd_drives_the_downloaded_image),
      cmocka_unit_test(test_self_test_on_sim_image),
      cmocka_unit_test(test_unknown_trap_stops_the_sim),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
