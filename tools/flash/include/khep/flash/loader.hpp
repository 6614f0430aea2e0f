// The host side of the Khepera II download hand-shake (khepera2-hardware.md
// 8.2 and 8.8), over an open khep::io::SerialPort.
//
// RAM route (what NRS download.cc and MicroPsi do):
//   [wait for the banner line ending "Serial Communication Protocol"]
//   -> "run sloader\n"
//   <- "S format Motorola loader mode..."   (waited for briefly; optional)
//   -> each record + "\n", optionally paced, reading back all the while
//   <- "S: download terminated"            success; the program starts and
//                                           every later byte is its output
//   <- any other line starting "S:"        the loader's error: stop
// Flash route (NRS --flash): "sfill\n" instead of "run sloader\n", the
// records, then "flash E\n", "flash W\n", "run user-flash\n".
//
// Every robot string is a field of LoaderStrings, because all of them come
// from reading two third-party clients, not from a K-Team document
// (UNCERTAIN, sheet 8.2). Nothing here prints: the caller sees everything
// through an Observer. Not thread-safe; one download per port at a time.
#ifndef KHEP_TOOLS_FLASH_LOADER_HPP_
#define KHEP_TOOLS_FLASH_LOADER_HPP_

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "khep/io/serial_port.hpp"

namespace khep::flash {

// Running mode (the knob on the robot) to baud rate, all serial-protocol
// modes. Source: NRS download.cc as summarised in sheet 8.1 (1 9600,
// 2 19200, 3 38400, 8 57600, 9 115200). UNCERTAIN: the K-Team manual's own
// table (section 3.1.3) was not retrievable; --baud overrides the table.
struct ModeBaud {
  int mode;
  int baud;
};
inline constexpr ModeBaud kModes[] = {{1, 9600}, {2, 19200}, {3, 38400}, {8, 57600}, {9, 115200}};
// The project's default: mode 9, 115200 baud, as khepd and khep-sim use.
inline constexpr int kDefaultMode = 9;
// The baud rate of a mode; std::nullopt for a mode not in kModes.
std::optional<int> BaudForMode(int mode);

enum class Route : uint8_t {
  kRam = 0,  // run sloader: the program starts after the end record
  kFlash,    // sfill + flash E/W + run user-flash
};

// What the robot says and what we type (sheet 8.2; UNCERTAIN, see top).
struct LoaderStrings {
  std::string banner_suffix = "Serial Communication Protocol";
  std::string loader_banner_prefix = "S format Motorola loader";
  std::string done_prefix = "S: download terminated";
  std::string error_prefix = "S:";
  std::string ram_command = "run sloader";
  std::string flash_fill_command = "sfill";
  std::vector<std::string> flash_commands = {"flash E", "flash W", "run user-flash"};
};

struct DownloadOptions {
  Route route = Route::kRam;
  int pace_ms = 0;           // pause after each record (MicroPsi: ~1)
  bool wait_banner = false;  // wait for the reset banner first
  int banner_timeout_ms = 60000;
  int loader_wait_ms = 1000;  // for the loader banner; then carry on
  // After the last record, for "S: download terminated". Counted from when
  // the line can have carried the whole download at the port's baud (the
  // writes end early when a driver or pty buffer takes them), and at least
  // the time to drain a full kernel tty buffer (4096 bytes).
  int end_timeout_ms = 5000;
  // Flash route: time given to each of flash E and flash W before the next
  // command (UNCERTAIN: what they print and how long they take is unknown;
  // NRS sends them back to back).
  int flash_step_ms = 2000;
  LoaderStrings strings;
};

// Where a download stands, for progress displays.
struct Progress {
  size_t records_done = 0;
  size_t records_total = 0;
  size_t bytes_done = 0;  // characters written, line ends included
  size_t bytes_total = 0;
  uint64_t elapsed_us = 0;  // since the first record was written
};

// Callbacks; all run on the caller's thread, inside Download().
class Observer {
 public:
  virtual ~Observer() = default;
  // A status line from the downloader ("sent run sloader", warnings).
  virtual void OnNote(const std::string& text) { (void)text; }
  // A line the robot printed before the program started (CR/LF removed).
  virtual void OnRobotLine(const std::string& line) { (void)line; }
  // After every record written.
  virtual void OnProgress(const Progress& p) { (void)p; }
};

enum class Status : uint8_t {
  kOk = 0,
  kLinkError,    // write timeout, hang-up, read error
  kLoaderError,  // the loader printed an "S:" error line
  kNoBanner,     // --wait-banner and no banner in time
  kNoEnd,        // RAM route: no "S: download terminated" in time
  kInterrupted,  // the cancel flag was set
};
const char* StatusName(Status s);

struct DownloadResult {
  Status status = Status::kOk;
  std::string message;  // why, for the user; empty when kOk
  bool saw_loader_banner = false;
  bool saw_done = false;  // "S: download terminated" arrived
  size_t records_sent = 0;
  size_t bytes_sent = 0;
  uint64_t elapsed_us = 0;      // records only (not banner waits)
  size_t unreadable_bytes = 0;  // non-text bytes before the program ran
  // Bytes that arrived after the done line (RAM route) or after
  // "run user-flash" (flash route): the program's first output.
  std::vector<uint8_t> program_output;
};

// Runs the hand-shake and streams lines (each one record's characters, no
// line end) over port, which must be open. Returns when the program has
// been started or on the first failure. cancel, when not null, is polled
// between steps (e.g. set by SIGINT).
DownloadResult Download(io::SerialPort& port, const std::vector<std::string>& lines,
                        const DownloadOptions& options, Observer& observer,
                        const std::atomic<bool>* cancel = nullptr);

}  // namespace khep::flash

#endif  // KHEP_TOOLS_FLASH_LOADER_HPP_
