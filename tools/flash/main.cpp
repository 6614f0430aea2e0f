// khep-flash: downloads an S-record image into a Khepera II through its ROM
// S-loader (khepera2-hardware.md 8.2, 8.8), or into anything that behaves
// like it (khep-sim). See --help for options and exit codes.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "console.hpp"
#include "khep/flash/loader.hpp"
#include "khep/flash/monitor.hpp"
#include "khep/io/serial_port.hpp"
#include "khep/srec.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  // link or loader failure
constexpr int kExitUsage = 2;    // bad arguments or a bad image file

std::atomic<bool> g_cancel{false};

void OnSignal(int) { g_cancel.store(true); }

std::string Hex(uint64_t v) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%06llX", static_cast<unsigned long long>(v));
  return buf;
}

std::string Seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", s);
  return buf;
}

struct Args {
  std::string image;
  std::string port;
  int mode = 0;
  int baud = 0;
  bool flash = false;
  int pace_ms = 0;
  bool wait_banner = false;
  int banner_timeout_s = 60;
  int loader_wait_ms = 1000;
  int end_timeout_ms = 5000;
  int flash_step_ms = 2000;
  bool dry_run = false;
  bool force = false;
  double attach_s = 0;
  bool expect_hello = false;
  int self_test = -1;  // SELF_TEST flags, -1: none
  bool quiet = false;
  std::string progress = "auto";
};

void PrintSummary(const Args& a, const khep::srec::FileReport& rep, int baud, std::ostream& out) {
  size_t header = 0;
  size_t ends = 0;
  size_t counts = 0;
  for (const auto& r : rep.records) {
    header += r.record.is_header();
    ends += r.record.is_end();
    counts += r.record.is_count();
  }
  const auto& img = rep.image;
  out << "image: " << a.image << ": " << rep.lines << " lines, " << rep.records.size()
      << " records (" << rep.data_records << " data, " << header << " header, " << counts
      << " count, " << ends << " end)\n";
  if (!img.empty()) {
    out << "  loads " << img.size_bytes() << " bytes at " << Hex(img.low()) << ".."
        << Hex(img.high_end() - 1) << " (" << img.segments().size() << " segment"
        << (img.segments().size() == 1 ? "" : "s") << ")";
    if (img.entry) out << ", entry " << Hex(*img.entry);
    if (!img.header.empty()) out << ", header \"" << img.header << "\"";
    out << "\n";
  }
  out << "  download: " << rep.download_bytes
      << " characters (records + LF), 11 bits each at 8N2\n";
  for (const khep::flash::ModeBaud& m : khep::flash::kModes) {
    if (!a.dry_run && m.baud != baud && m.baud != 38400 && m.baud != 115200) continue;
    out << "    mode " << m.mode << ", " << m.baud
        << " baud: " << Seconds(khep::srec::DownloadSeconds(rep.download_bytes, m.baud))
        << (m.baud == baud ? "  <- selected" : "") << "\n";
  }
  bool listed = false;
  for (const khep::flash::ModeBaud& m : khep::flash::kModes) listed |= m.baud == baud;
  if (!listed) {
    out << "    " << baud
        << " baud: " << Seconds(khep::srec::DownloadSeconds(rep.download_bytes, baud))
        << "  <- selected\n";
  }
  if (a.pace_ms > 0) {
    out << "  pacing adds " << Seconds(static_cast<double>(rep.records.size()) * a.pace_ms / 1000.0)
        << "\n";
  }
}

// Non-blank lines of the file, trimmed: what --force sends.
std::vector<std::string> RawLines(const std::string& path, bool* ok) {
  std::vector<std::string> out;
  FILE* f = std::fopen(path.c_str(), "rb");
  *ok = f != nullptr;
  if (!f) return out;
  std::string cur;
  auto flush = [&out, &cur]() {
    size_t b = cur.find_first_not_of(" \t\r\v\f");
    size_t e = cur.find_last_not_of(" \t\r\v\f");
    if (b != std::string::npos) out.push_back(cur.substr(b, e - b + 1));
    cur.clear();
  };
  for (int c; (c = std::fgetc(f)) != EOF;) {
    if (c == '\n')
      flush();
    else
      cur.push_back(static_cast<char>(c));
  }
  flush();
  std::fclose(f);
  return out;
}

// The self-test's verdict (firmware/hal/khepera2/README.md, "Self-test").
int SelfTestVerdict(const khep::flash::SelfTestTally& st, bool sent, const Args& a) {
  if (!sent) {
    std::cerr << "khep-flash: --self-test: the program sent no INFO within " << a.attach_s
              << " s, so SELF_TEST was not sent\n";
    return kExitFailure;
  }
  std::cout << "self-test (flags " << a.self_test << "): " << st.ok << " OK, " << st.skipped
            << " SKIPPED, " << st.failed << " FAILED";
  if (st.guessed_called > 0) {
    std::cout << "; " << st.guessed_called << " line(s) from GUESSED codes: check them by hand "
              << "(firmware/hal/khepera2/README.md, Self-test)";
  }
  std::cout << "\n";
  if (st.nacked) {
    std::cerr << "khep-flash: --self-test: the program refused SELF_TEST (NACK)\n";
    return kExitFailure;
  }
  if (!st.done || !st.acked) {
    std::cerr << "khep-flash: --self-test: no " << (st.done ? "ACK" : "DONE line") << " within "
              << a.attach_s << " s (raise --attach)\n";
    return kExitFailure;
  }
  const int lines = st.ok + st.skipped + st.failed;
  if (st.done_calls != lines) {
    std::cerr << "khep-flash: --self-test: DONE counts " << st.done_calls << " lines, " << lines
              << " arrived (lost on the line?)\n";
    return kExitFailure;
  }
  return st.failed > 0 ? kExitFailure : kExitOk;
}

int Attach(khep::io::SerialPort& port, const khep::flash::DownloadResult& res, const Args& a) {
  std::cout << "attached for " << a.attach_s << " s; program output:\n" << std::flush;
  khep::flash::ProgramMonitor mon(std::cout);
  const uint64_t t0 = khep::io::MonotonicUs();
  mon.Feed(res.program_output.data(), res.program_output.size(), 0);
  const uint64_t end = t0 + static_cast<uint64_t>(a.attach_s * 1e6);
  bool self_test_sent = false;
  while (!g_cancel.load()) {
    const uint64_t now = khep::io::MonotonicUs();
    if (now >= end) break;
    if (a.self_test >= 0 && !self_test_sent && mon.saw_info()) {
      ::khep_self_test m{static_cast<uint8_t>(a.self_test)};
      const khep::link::EncodedFrame f = khep::link::Encode(m, 1);
      const khep::io::IoError we = port.Write(f.data(), f.size, 1000);
      if (!we.ok()) {
        std::cerr << "khep-flash: --self-test: writing SELF_TEST to " << a.port
                  << " failed: " << we.message << "\n";
        return kExitFailure;
      }
      std::cout << "sent SELF_TEST flags " << a.self_test << "\n" << std::flush;
      self_test_sent = true;
    }
    const khep::flash::SelfTestTally& st = mon.self_test();
    if (self_test_sent && ((st.done && st.acked) || st.nacked)) break;
    port.WaitReadable(static_cast<int>(std::min<uint64_t>((end - now) / 1000 + 1, 100)));
    uint8_t buf[512];
    khep::io::ReadResult r = port.Read(buf, sizeof buf);
    if (!r.error.ok()) {
      std::cout << "port closed: " << r.error.message << "\n";
      break;
    }
    mon.Feed(buf, r.n, (khep::io::MonotonicUs() - t0) / 1000);
  }
  mon.Finish();
  std::cout << std::flush;
  if (a.self_test >= 0) {
    const int rc = SelfTestVerdict(mon.self_test(), self_test_sent, a);
    if (rc != kExitOk) return rc;
  }
  if (a.expect_hello && !mon.saw_hello()) {
    std::cerr << "khep-flash: no HELLO from the program within " << a.attach_s << " s\n";
    return kExitFailure;
  }
  if (mon.saw_hello() && !mon.hello_matches()) {
    std::cerr << "khep-flash: warning: the program's protocol version or schema "
                 "hash differs from this build's\n";
  }
  return kExitOk;
}

}  // namespace

static int FlashMain(int argc, char** argv) {
  Args a;
  CLI::App app{
      "khep-flash: download a Motorola S-record image (.s37) into a Khepera II "
      "through its ROM S-loader.\nThe whole file is checked first (checksums, "
      "addresses in user RAM 0x108000-0x13FFFF, one end record); a bad file is "
      "refused with its line number and nothing is sent.",
      "khep-flash"};
  app.footer(
      "Hand-shake (khepera2-hardware.md 8.2): [wait for the banner] 'run sloader', "
      "the records one per line, success on 'S: download terminated', failure on "
      "any other 'S:' line. --flash: 'sfill', the records, 'flash E', 'flash W', "
      "'run user-flash'.\n"
      "Modes (UNCERTAIN, from NRS download.cc; --baud overrides): 1=9600 2=19200 "
      "3=38400 8=57600 9=115200; default mode 9.\n"
      "Exit codes: 0 success; 1 link or loader failure (port, timeout, loader "
      "error, no banner, no HELLO with --expect-hello, a self-test that FAILED or did "
      "not end); 2 usage error or bad image "
      "file (nothing sent).\n");
  app.add_option("image", a.image, "S-record file (.s37)")->required();
  app.add_option("--port", a.port, "Serial device, e.g. /dev/ttyUSB0 or a khep-sim pty");
  auto* mode = app.add_option("--mode", a.mode, "Robot running mode (sets the baud rate)")
                   ->check(CLI::IsMember({1, 2, 3, 8, 9}));
  auto* baud = app.add_option("--baud", a.baud, "Baud rate (overrides the mode table)")
                   ->check(CLI::IsMember({9600, 19200, 38400, 57600, 115200}));
  mode->excludes(baud);
  baud->excludes(mode);
  app.add_flag("--flash", a.flash, "Store the image in flash (sfill ... run user-flash)");
  app.add_option("--pace-ms", a.pace_ms, "Pause after each record, ms (default 0)")
      ->check(CLI::Range(0, 1000));
  app.add_flag("--wait-banner", a.wait_banner,
               "Wait for the robot's reset banner ('... Serial Communication Protocol') first");
  app.add_option("--banner-timeout", a.banner_timeout_s,
                 "Seconds to wait for the banner (default 60)")
      ->check(CLI::Range(1, 3600));
  app.add_option("--loader-wait-ms", a.loader_wait_ms,
                 "Wait for the loader banner, ms (default 1000; then carry on)")
      ->check(CLI::Range(0, 60000));
  app.add_option("--end-timeout-ms", a.end_timeout_ms,
                 "Wait for 'S: download terminated' after the last record, ms (default 5000)")
      ->check(CLI::Range(0, 600000));
  app.add_option("--flash-step-ms", a.flash_step_ms,
                 "--flash: wait after 'flash E' and 'flash W', ms (default 2000; UNCERTAIN)")
      ->check(CLI::Range(0, 600000));
  app.add_flag("--dry-run", a.dry_run, "Validate and print the image summary only");
  app.add_flag("--force", a.force,
               "Send the file's lines even if validation fails (to test a loader)");
  app.add_option("--attach", a.attach_s,
                 "After success stay attached SECONDS and decode the program's output")
      ->check(CLI::Range(0.0, 86400.0));
  auto* expect = app.add_flag("--expect-hello", a.expect_hello,
                              "With --attach: exit 1 unless the program sends a khep HELLO");
  auto* self_test =
      app.add_option("--self-test", a.self_test,
                     "With --attach: once the program has sent INFO, send SELF_TEST with "
                     "these flags and print each KTEST line with the kernel call's name and "
                     "how sure its code is (bit 0: move the wheels, LIFT THE ROBOT; bit 1: "
                     "the GUESSED tim_get_ticcount; bit 2: the IR block words). Exit 1 "
                     "if a call FAILED or the test did not end")
          ->check(CLI::Range(0, 7));
  app.add_flag("-q,--quiet", a.quiet, "No notes and no progress");
  app.add_option("--progress", a.progress, "auto (bar on a terminal), bar or lines")
      ->check(CLI::IsMember({"auto", "bar", "lines"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  if ((expect->count() > 0 || self_test->count() > 0) && a.attach_s <= 0) {
    std::cerr << "khep-flash: " << (self_test->count() > 0 ? "--self-test" : "--expect-hello")
              << " needs --attach SECONDS\n";
    return kExitUsage;
  }
  if (a.port.empty() && !a.dry_run) {
    std::cerr << "khep-flash: --port is required (or use --dry-run)\n";
    return kExitUsage;
  }
  const int chosen_baud =
      a.baud ? a.baud : *khep::flash::BaudForMode(a.mode ? a.mode : khep::flash::kDefaultMode);

  const khep::srec::FileReport rep = khep::srec::ValidateFile(a.image);
  for (const auto& w : rep.warnings) {
    std::cerr << a.image << ": warning: " << khep::srec::ToString(w) << "\n";
  }
  for (const auto& e : rep.errors) {
    std::cerr << a.image << ": " << khep::srec::ToString(e) << "\n";
  }
  if (rep.errors_truncated) std::cerr << a.image << ": (more errors not listed)\n";
  std::vector<std::string> lines;
  if (!rep.ok()) {
    if (!a.force || (rep.errors.size() == 1 && rep.errors[0].error == khep::srec::Error::kIo)) {
      std::cerr << "khep-flash: " << a.image << " refused: " << rep.errors.size()
                << (rep.errors_truncated ? "+" : "") << " error"
                << (rep.errors.size() == 1 ? "" : "s") << "; nothing sent\n";
      return kExitUsage;
    }
    bool ok = false;
    lines = RawLines(a.image, &ok);
    std::cerr << "khep-flash: --force: sending " << lines.size()
              << " lines of an invalid file as they are\n";
  } else {
    for (const auto& r : rep.records) lines.push_back(r.text);
  }
  PrintSummary(a, rep, chosen_baud, std::cout);
  std::cout << std::flush;
  if (a.dry_run) {
    std::cout << (rep.ok() ? "dry run: image valid, nothing sent\n"
                           : "dry run: image INVALID, nothing sent\n");
    return rep.ok() ? kExitOk : kExitUsage;
  }

  khep::io::SerialPort port;
  khep::io::IoError oe = port.Open(a.port, chosen_baud);
  if (!oe.ok()) {
    std::cerr << "khep-flash: " << oe.message << "\n";
    return kExitFailure;
  }
  std::cout << "port " << a.port << " open at " << chosen_baud << " baud 8N2"
            << (a.flash ? ", flash route" : ", RAM route") << "\n"
            << std::flush;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  khep::flash::DownloadOptions o;
  o.route = a.flash ? khep::flash::Route::kFlash : khep::flash::Route::kRam;
  o.pace_ms = a.pace_ms;
  o.wait_banner = a.wait_banner;
  o.banner_timeout_ms = a.banner_timeout_s * 1000;
  o.loader_wait_ms = a.loader_wait_ms;
  o.end_timeout_ms = a.end_timeout_ms;
  o.flash_step_ms = a.flash_step_ms;
  const bool tty = a.progress == "bar" || (a.progress == "auto" && isatty(STDOUT_FILENO));
  khep::flash::ConsoleObserver obs(std::cout, tty, a.quiet);
  khep::flash::DownloadResult res = khep::flash::Download(port, lines, o, obs, &g_cancel);
  obs.Finish();
  if (res.status != khep::flash::Status::kOk) {
    std::cerr << "khep-flash: " << khep::flash::StatusName(res.status) << ": " << res.message
              << " (after " << res.records_sent << " of " << lines.size() << " records)\n";
    if (res.unreadable_bytes > 0) {
      std::cerr << "khep-flash: " << res.unreadable_bytes
                << " unreadable bytes came back: is the baud rate right (mode knob)?\n";
    }
    if (res.status == khep::flash::Status::kLoaderError ||
        res.status == khep::flash::Status::kNoEnd) {
      std::cerr << "khep-flash: the robot may be left in the loader: press reset\n";
    }
    return kExitFailure;
  }
  const double secs = static_cast<double>(res.elapsed_us) / 1e6;
  std::cout << "download complete: " << res.records_sent << " records, " << res.bytes_sent
            << " bytes in " << Seconds(secs);
  if (secs > 0) {
    char rate[32];
    std::snprintf(rate, sizeof rate, " (%.0f B/s)", static_cast<double>(res.bytes_sent) / secs);
    std::cout << rate;
  }
  std::cout << (a.flash ? "; stored in flash and started with run user-flash\n"
                        : "; the program started\n")
            << std::flush;
  if (a.attach_s > 0) return Attach(port, res, a);
  return kExitOk;
}

// No exception leaves main: what failed is named, with the documented exit
// code (2 bad input, 1 run-time failure).
int main(int argc, char** argv) {
  try {
    return FlashMain(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "khep-flash: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "khep-flash: failed: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "khep-flash: failed: an unknown exception\n");
    return 1;
  }
}
