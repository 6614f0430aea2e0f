// khep-flash, the real program, over a real pseudo-terminal against a small
// in-test robot: a loader peer that behaves as khepera2-hardware.md 8.8
// describes (banner, "run sloader" / "sfill", records parsed character by
// character with khep::srec::StreamParser, "S:" error lines, "S: download
// terminated", then the program's output). Also the usage errors, the dry
// run and the refusal of corrupted files before anything is sent.
//
// argv[1] is the khep-flash executable (passed by CMake).
#include <fcntl.h>
#include <poll.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "khep/io/pty.hpp"
#include "khep/link/protocol.hpp"
#include "khep/srec.hpp"

#include "cmocka_cpp.hpp"

namespace {

const char* g_flash = nullptr;  // path of khep-flash

constexpr uint32_t kBase = 0x108000;

// The robot side.
struct PeerConfig {
  bool loader_banner = true;      // print "S format Motorola loader mode"
  bool send_done = true;          // print "S: download terminated"
  int fail_at_record = -1;        // data record index that gets "S: wrong checksum"
  std::string program_output;     // sent in the same write as the done line
  bool banner_on_prompt = false;  // send the reset banner once khep-flash asks
};

class LoaderPeer {
 public:
  explicit LoaderPeer(const PeerConfig& c) : cfg_(c) {
    khep::io::IoError e = pty_.Open(115200);
    if (!e.ok()) fail_msg("pty: %s", e.message.c_str());
  }
  const std::string& path() const { return pty_.slave_path(); }
  int fd() const { return pty_.fd(); }

  void SendBanner() {
    Send("\r\nROM of minirobot KHEPERA II\r\nSerial Communication Protocol\r\n");
    banner_sent = true;
  }

  void Poll() {
    uint8_t buf[512];
    size_t n;
    while ((n = pty_.Read(buf, sizeof buf)) > 0) {
      if (cfg_.banner_on_prompt && !banner_sent) bytes_before_banner += n;
      for (size_t i = 0; i < n; i++) OnChar(static_cast<char>(buf[i]));
    }
  }

  // What the peer saw.
  std::string received;               // every byte
  std::vector<std::string> commands;  // protocol-mode lines, in order
  std::vector<std::string> errors;    // "S:" lines it printed
  khep::srec::Image ram;              // run sloader download
  khep::srec::Image flash;            // sfill download
  size_t data_records = 0;
  size_t end_records = 0;
  std::string program_input;  // bytes after the end record
  bool program_started = false;
  bool banner_sent = false;
  size_t bytes_before_banner = 0;

 private:
  enum class Mode { kProtocol, kLoader, kProgram };

  void Send(const std::string& s) {
    if (!pty_.Write(s, 2000)) fail_msg("peer write failed");
  }

  void Fail(const std::string& line) {
    errors.push_back(line);
    Send(line + "\r\n");
    mode_ = Mode::kProtocol;
  }

  void OnChar(char c) {
    received.push_back(c);
    switch (mode_) {
      case Mode::kProgram:
        program_input.push_back(c);
        return;
      case Mode::kProtocol:
        if (c == '\r' || c == '\n') {
          if (!line_.empty()) OnCommand(line_);
          line_.clear();
        } else {
          line_.push_back(c);
        }
        return;
      case Mode::kLoader:
        break;
    }
    khep::srec::StreamParser::Result r = parser_.Feed(c);
    if (r == khep::srec::StreamParser::Result::kError) {
      Fail(parser_.error() == khep::srec::Error::kBadChecksum ? "S: wrong checksum"
                                                              : "S: bad record");
      return;
    }
    if (r != khep::srec::StreamParser::Result::kRecord) return;
    const khep::srec::Record& rec = parser_.record();
    khep::srec::Image& img = flash_route_ ? flash : ram;
    if (rec.is_data()) {
      if (static_cast<int>(data_records) == cfg_.fail_at_record) {
        Fail("S: wrong checksum");
        return;
      }
      data_records++;
      if (!khep::srec::kUserRam.Contains(rec.address, rec.data.size())) {
        Fail("S: out of memory");
        return;
      }
      img.Add(rec.address, rec.data);
    } else if (rec.is_end()) {
      end_records++;
      img.entry = rec.address;
      if (!cfg_.send_done) return;  // a silent loader
      if (flash_route_) {
        Send("S: download terminated\r\n");
        mode_ = Mode::kProtocol;
      } else {
        Send("S: download terminated\r\n" + cfg_.program_output);
        program_started = true;
        mode_ = Mode::kProgram;
      }
    }
  }

  void OnCommand(const std::string& cmd) {
    commands.push_back(cmd);
    if (cmd == "run sloader" || cmd == "sfill") {
      flash_route_ = (cmd == "sfill");
      parser_.Reset();
      mode_ = Mode::kLoader;
      if (cfg_.loader_banner) Send("S format Motorola loader mode\r\n");
    } else if (cmd == "flash E" || cmd == "flash W") {
      Send(cmd == "flash E" ? "erasing\r\n" : "writing\r\n");
    } else if (cmd == "run user-flash") {
      if (!flash.empty()) {
        Send(cfg_.program_output);
        program_started = true;
        mode_ = Mode::kProgram;
      }
    } else {
      Send("Command not found\r\n");
    }
  }

  PeerConfig cfg_;
  khep::io::PtyMaster pty_;
  Mode mode_ = Mode::kProtocol;
  bool flash_route_ = false;
  std::string line_;
  khep::srec::StreamParser parser_;
};

struct Run {
  int exit_code = -1;
  std::string output;  // stdout and stderr, interleaved
  uint64_t elapsed_us = 0;
};

// Runs khep-flash with args; the peer (if any) is served until it exits.
Run RunFlash(const std::vector<std::string>& args, LoaderPeer* peer, int timeout_ms = 30000) {
  int pipefd[2];
  assert_int_equal(pipe(pipefd), 0);
  const uint64_t t0 = khep::io::MonotonicUs();
  pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) {
    dup2(pipefd[1], 1);
    dup2(pipefd[1], 2);
    close(pipefd[0]);
    close(pipefd[1]);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(g_flash));
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(g_flash, argv.data());
    _exit(127);
  }
  close(pipefd[1]);
  fcntl(pipefd[0], F_SETFL, O_NONBLOCK);
  Run run;
  bool exited = false;
  bool eof = false;
  int status = 0;
  while (!exited || !eof) {
    struct pollfd fds[2];
    nfds_t nf = 0;
    if (!eof) fds[nf++] = {pipefd[0], POLLIN, 0};
    const nfds_t peer_index = nf;
    if (peer) fds[nf++] = {peer->fd(), POLLIN, 0};
    poll(fds, nf, 5);
    // A master without an open slave reports POLLHUP at once: do not spin.
    if (peer && (fds[peer_index].revents & POLLHUP) && !(fds[peer_index].revents & POLLIN)) {
      usleep(5000);
    }
    char buf[4096];
    ssize_t n;
    while ((n = read(pipefd[0], buf, sizeof buf)) > 0) {
      run.output.append(buf, static_cast<size_t>(n));
    }
    if (n == 0) eof = true;
    if (peer) {
      peer->Poll();
      if (!peer->banner_sent && run.output.find("press reset") != std::string::npos) {
        // A robot being reset takes a moment: khep-flash must wait for it.
        usleep(100000);
        peer->Poll();
        peer->SendBanner();
      }
    }
    if (!exited && waitpid(pid, &status, WNOHANG) == pid) exited = true;
    if (khep::io::MonotonicUs() - t0 > static_cast<uint64_t>(timeout_ms) * 1000) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      close(pipefd[0]);
      fail_msg("khep-flash did not finish in %d ms; output:\n%s", timeout_ms, run.output.c_str());
    }
  }
  run.elapsed_us = khep::io::MonotonicUs() - t0;
  close(pipefd[0]);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return run;
}

void ExpectExit(const Run& r, int code) {
  if (r.exit_code != code) {
    fail_msg("exit %d, expected %d; output:\n%s", r.exit_code, code, r.output.c_str());
  }
}

void ExpectOutput(const Run& r, const std::string& text) {
  if (r.output.find(text) == std::string::npos) {
    fail_msg("output lacks \"%s\"; output:\n%s", text.c_str(), r.output.c_str());
  }
}

// A test image: n bytes at kBase (byte i = i * 31 + 7), 16 per S3 record.
khep::srec::Image TestImage(size_t n) {
  std::vector<uint8_t> bytes(n);
  for (size_t i = 0; i < n; i++) bytes[i] = static_cast<uint8_t>(i * 31 + 7);
  khep::srec::Image img;
  img.Add(kBase, bytes);
  img.entry = kBase;
  img.header = "test.s37";
  return img;
}

std::vector<std::string> TestLines(size_t n) { return khep::srec::WriteImage(TestImage(n)); }

// Writes lines (CR LF, like objcopy) to a fresh temporary file.
std::string WriteFile(const std::vector<std::string>& lines) {
  static int counter = 0;
  std::string path =
      "/tmp/khep_flash_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++) + ".s37";
  FILE* f = std::fopen(path.c_str(), "wb");
  assert_non_null(f);
  for (const std::string& l : lines) std::fprintf(f, "%s\r\n", l.c_str());
  std::fclose(f);
  return path;
}

bool SameImage(const khep::srec::Image& a, const khep::srec::Image& b) {
  if (a.segments().size() != b.segments().size() || a.entry != b.entry) return false;
  for (size_t i = 0; i < a.segments().size(); i++) {
    if (a.segments()[i].address != b.segments()[i].address ||
        a.segments()[i].bytes != b.segments()[i].bytes) {
      return false;
    }
  }
  return true;
}

std::string Frames(const std::vector<khep::link::Message>& msgs) {
  std::string out;
  uint8_t seq = 0;
  for (const auto& m : msgs) {
    khep::link::EncodedFrame f = khep::link::Encode(m, seq++);
    out.append(reinterpret_cast<const char*>(f.data()), f.size);
  }
  return out;
}

std::string HelloAndText() {
  ::khep_hello h{};
  h.proto_version = KHEP_PROTO_VERSION;
  h.fw_version = 0x0001;
  h.schema_hash = KHEP_SCHEMA_HASH;
  h.board = KHEP_BOARD_KHEPERA2;
  h.boot_reason = KHEP_BOOT_POWER_ON;
  ::khep_text t{};
  const char msg[] = "hello from the robot";
  t.len = sizeof msg - 1;
  std::snprintf(t.text, sizeof t.text, "%s", msg);
  ::khep_telemetry tel{};
  return Frames({h, t, tel, tel, tel});
}

// ---- tests ----

void test_usage_errors(void** state) {
  (void)state;
  const std::string good = WriteFile(TestLines(64));
  ExpectExit(RunFlash({}, nullptr), 2);
  ExpectExit(RunFlash({good}, nullptr), 2);  // no --port, no --dry-run
  ExpectExit(RunFlash({good, "--dry-run", "--mode", "4"}, nullptr), 2);
  ExpectExit(RunFlash({good, "--dry-run", "--mode", "3", "--baud", "9600"}, nullptr), 2);
  ExpectExit(RunFlash({good, "--dry-run", "--baud", "12345"}, nullptr), 2);
  Run r = RunFlash({"/nonexistent/x.s37", "--dry-run"}, nullptr);
  ExpectExit(r, 2);
  ExpectOutput(r, "cannot read file");
  r = RunFlash({good, "--port", "/nonexistent/ttyKHEP"}, nullptr);
  ExpectExit(r, 1);
  r = RunFlash({"--help"}, nullptr);
  ExpectExit(r, 0);
  ExpectOutput(r, "Exit codes: 0 success; 1 link or loader failure");
  std::remove(good.c_str());
}

void test_dry_run_prints_download_times(void** state) {
  (void)state;
  const std::vector<std::string> lines = TestLines(3000);
  const std::string path = WriteFile(lines);
  Run r = RunFlash({path, "--dry-run", "--mode", "3"}, nullptr);
  ExpectExit(r, 0);
  size_t chars = 0;
  for (const std::string& l : lines) chars += l.size() + 1;
  char want[128];
  std::snprintf(want, sizeof want, "mode 3, 38400 baud: %.1f s  <- selected",
                khep::srec::DownloadSeconds(chars, 38400));
  ExpectOutput(r, want);
  std::snprintf(want, sizeof want, "mode 9, 115200 baud: %.1f s",
                khep::srec::DownloadSeconds(chars, 115200));
  ExpectOutput(r, want);
  ExpectOutput(r, "download: " + std::to_string(chars) + " characters");
  ExpectOutput(r, "loads 3000 bytes at 0x108000..0x108BB7 (1 segment), entry 0x108000");
  ExpectOutput(r, "dry run: image valid, nothing sent");
  std::remove(path.c_str());
}

// Each corrupted file is refused with its line number; the robot hears
// nothing.
void test_bad_files_refused_before_sending(void** state) {
  (void)state;
  struct Case {
    const char* name;
    std::vector<std::string> lines;
    const char* expect;
  };
  std::vector<Case> cases;
  std::vector<std::string> l = TestLines(200);  // S0, 13 data, S7: 15 lines
  assert_int_equal(l.size(), 15);
  {
    std::vector<std::string> c = l;
    c[4].back() = c[4].back() == '0' ? '1' : '0';
    cases.push_back({"checksum", c, ": line 5: bad checksum"});
  }
  {
    std::vector<std::string> c = l;
    const uint8_t two[2] = {0xAB, 0xCD};
    c.insert(c.begin() + 2, khep::srec::FormatRecord(3, 0x140000, two, 2));
    cases.push_back({"range", c, ": line 3: address out of range: 0x140000..0x140001"});
  }
  {
    std::vector<std::string> c = l;
    c.pop_back();
    cases.push_back({"no end", c, ": file: missing end record"});
  }
  {
    std::vector<std::string> c = l;
    c.push_back(c.back());
    cases.push_back({"two ends", c, ": line 16: duplicate end record"});
  }
  {
    std::vector<std::string> c = l;
    c[7][9] = 'Z';
    cases.push_back({"hex", c, ": line 8: bad hex"});
  }
  {
    std::vector<std::string> c = l;
    c[9].pop_back();
    cases.push_back({"odd", c, ": line 10: odd length"});
  }
  for (const Case& c : cases) {
    const std::string path = WriteFile(c.lines);
    LoaderPeer peer(PeerConfig{});
    Run r = RunFlash({path, "--port", peer.path()}, &peer);
    ExpectExit(r, 2);
    ExpectOutput(r, path + c.expect);
    ExpectOutput(r, "nothing sent");
    if (!peer.received.empty()) fail_msg("%s: %zu bytes sent", c.name, peer.received.size());
    std::remove(path.c_str());
  }
}

void test_ram_download(void** state) {
  (void)state;
  const std::vector<std::string> lines = TestLines(3000);  // 188 data records
  const std::string path = WriteFile(lines);
  LoaderPeer peer(PeerConfig{});
  Run r = RunFlash({path, "--port", peer.path(), "--mode", "9"}, &peer);
  ExpectExit(r, 0);
  ExpectOutput(r, "robot: S format Motorola loader mode");
  ExpectOutput(r, "robot: S: download terminated");
  ExpectOutput(r, "download complete: " + std::to_string(lines.size()) + " records");
  ExpectOutput(r, "progress: 100 % " + std::to_string(lines.size()) + "/" +
                      std::to_string(lines.size()) + " records");
  assert_int_equal(peer.commands.size(), 1);
  assert_string_equal(peer.commands[0].c_str(), "run sloader");
  assert_true(peer.errors.empty());
  assert_int_equal(peer.data_records, 188);
  assert_int_equal(peer.end_records, 1);
  assert_true(SameImage(peer.ram, TestImage(3000)));
  // Exactly the records, one per line with LF, after the command.
  std::string expect = "run sloader\n";
  for (const std::string& l : lines) expect += l + "\n";
  assert_true(peer.received == expect);
  // Only the LF that ends the end record reaches the program (sheet 8.8.6).
  assert_string_equal(peer.program_input.c_str(), "\n");
  std::remove(path.c_str());
}

void test_no_loader_banner_carries_on(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  PeerConfig c;
  c.loader_banner = false;
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path(), "--loader-wait-ms", "200"}, &peer);
  ExpectExit(r, 0);
  ExpectOutput(r, "no loader banner within 200 ms; sending anyway");
  assert_true(SameImage(peer.ram, TestImage(100)));
  std::remove(path.c_str());
}

void test_loader_error_stops(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(3000));
  PeerConfig c;
  c.fail_at_record = 20;
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path()}, &peer);
  ExpectExit(r, 1);
  ExpectOutput(r, "loader error: the loader reported \"S: wrong checksum\"");
  ExpectOutput(r, "press reset");
  assert_int_equal(peer.end_records, 0);
  std::remove(path.c_str());
}

// --force sends a corrupted file; the peer's loader finds the bad record.
void test_forced_bad_file_reported_by_loader(void** state) {
  (void)state;
  std::vector<std::string> l = TestLines(400);
  l[10].back() = l[10].back() == '0' ? '1' : '0';
  const std::string path = WriteFile(l);
  LoaderPeer peer(PeerConfig{});
  Run r = RunFlash({path, "--port", peer.path(), "--force"}, &peer);
  ExpectExit(r, 1);
  ExpectOutput(r, ": line 11: bad checksum");
  ExpectOutput(r, "--force: sending 27 lines");
  ExpectOutput(r, "\"S: wrong checksum\"");
  assert_int_equal(peer.errors.size(), 1);
  assert_int_equal(peer.data_records, 9);  // records 1..9 of line 2..10
  std::remove(path.c_str());
}

void test_no_end_of_download_is_an_error(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  PeerConfig c;
  c.send_done = false;
  LoaderPeer peer(c);
  // 4096 B drain allowance at 115200 adds ~0.4 s to the 300 ms.
  Run r = RunFlash({path, "--port", peer.path(), "--end-timeout-ms", "300"}, &peer);
  ExpectExit(r, 1);
  ExpectOutput(r, "no end of download: no \"S: download terminated\" within 300 ms");
  assert_int_equal(peer.end_records, 1);
  std::remove(path.c_str());
}

void test_wait_banner(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  PeerConfig c;
  c.banner_on_prompt = true;
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path(), "--wait-banner"}, &peer);
  ExpectExit(r, 0);
  ExpectOutput(r, "robot: Serial Communication Protocol");
  ExpectOutput(r, "banner seen");
  assert_int_equal(peer.bytes_before_banner, 0);
  assert_true(SameImage(peer.ram, TestImage(100)));
  std::remove(path.c_str());
}

void test_wait_banner_timeout(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  LoaderPeer peer(PeerConfig{});
  peer.banner_sent = true;  // never send it
  Run r = RunFlash({path, "--port", peer.path(), "--wait-banner", "--banner-timeout", "1"}, &peer);
  ExpectExit(r, 1);
  ExpectOutput(r, "no banner: no line ending \"Serial Communication Protocol\"");
  assert_true(peer.received.empty());
  std::remove(path.c_str());
}

void test_flash_route(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(1000));
  PeerConfig c;
  c.program_output = HelloAndText();
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path(), "--flash", "--flash-step-ms", "100", "--attach",
                    "0.5", "--expect-hello"},
                   &peer);
  ExpectExit(r, 0);
  const std::vector<std::string> want = {"sfill", "flash E", "flash W", "run user-flash"};
  assert_int_equal(peer.commands.size(), want.size());
  for (size_t i = 0; i < want.size(); i++) {
    assert_string_equal(peer.commands[i].c_str(), want[i].c_str());
  }
  assert_true(SameImage(peer.flash, TestImage(1000)));
  assert_true(peer.ram.empty());
  ExpectOutput(r, "robot: erasing");
  ExpectOutput(r, "robot: writing");
  ExpectOutput(r, "HELLO protocol 1 (ours)");
  std::remove(path.c_str());
}

void test_attach_decodes_program_output(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  PeerConfig c;
  c.program_output = HelloAndText();
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path(), "--attach", "0.5", "--expect-hello"}, &peer);
  ExpectExit(r, 0);
  char schema[64];
  std::snprintf(schema, sizeof schema, "schema 0x%08x (matches)", KHEP_SCHEMA_HASH);
  ExpectOutput(r, "HELLO protocol 1 (ours), firmware 0.1, board khepera2, boot power-on, " +
                      std::string(schema));
  ExpectOutput(r, "TEXT: hello from the robot");
  ExpectOutput(r, "(further TELEMETRY frames only counted)");
  ExpectOutput(r, "program output: ");
  ExpectOutput(r, " 5 frames, HELLO 1, TELEMETRY 3, TEXT 1; bad crc 0");
  std::remove(path.c_str());
}

void test_attach_expect_hello_fails_on_plain_text(void** state) {
  (void)state;
  const std::string path = WriteFile(TestLines(100));
  PeerConfig c;
  c.program_output = "K-Team demo\r\n";
  LoaderPeer peer(c);
  Run r = RunFlash({path, "--port", peer.path(), "--attach", "0.3", "--expect-hello"}, &peer);
  ExpectExit(r, 1);
  ExpectOutput(r, "no khep frames; raw output:\nK-Team demo\\x0d\\n");
  ExpectOutput(r, "no HELLO from the program");
  std::remove(path.c_str());
}

void test_pacing_and_progress_bar(void** state) {
  (void)state;
  const std::vector<std::string> lines = TestLines(640);  // S0 + 40 + S7
  const std::string path = WriteFile(lines);
  LoaderPeer peer(PeerConfig{});
  Run r = RunFlash({path, "--port", peer.path(), "--pace-ms", "5", "--progress", "bar"}, &peer);
  ExpectExit(r, 0);
  if (r.elapsed_us < lines.size() * 5000) {
    fail_msg("42 records paced 5 ms took only %llu us",
             static_cast<unsigned long long>(r.elapsed_us));
  }
  ExpectOutput(r, "[##############################] 42/42 records");
  ExpectOutput(r, "ETA");
  assert_true(SameImage(peer.ram, TestImage(640)));
  std::remove(path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PATH-TO-khep-flash\n", argv[0]);
    return 2;
  }
  g_flash = argv[1];
  signal(SIGPIPE, SIG_IGN);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_usage_errors),
      cmocka_unit_test(test_dry_run_prints_download_times),
      cmocka_unit_test(test_bad_files_refused_before_sending),
      cmocka_unit_test(test_ram_download),
      cmocka_unit_test(test_no_loader_banner_carries_on),
      cmocka_unit_test(test_loader_error_stops),
      cmocka_unit_test(test_forced_bad_file_reported_by_loader),
      cmocka_unit_test(test_no_end_of_download_is_an_error),
      cmocka_unit_test(test_wait_banner),
      cmocka_unit_test(test_wait_banner_timeout),
      cmocka_unit_test(test_flash_route),
      cmocka_unit_test(test_attach_decodes_program_output),
      cmocka_unit_test(test_attach_expect_hello_fails_on_plain_text),
      cmocka_unit_test(test_pacing_and_progress_bar),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
