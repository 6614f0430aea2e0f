// The Khepera II ROM's S-record loader, robot side (hardware sheet 8.3,
// 8.8): a push-style state machine, no I/O. Bytes from the serial line go
// in; the loader's own output lines and, after the end record, the loaded
// image come out.
//
// Behaviour (sheet 8.8, "Simulator of the loader"):
//   - Start() queues the banner line and clears the image;
//   - everything before an upper-case 'S' is ignored (line ends, noise);
//   - S1/S2/S3 data and S7/S8/S9 end records are accepted with hex digits
//     in either case, with or without line ends between records (NRS sends
//     LF after each record, MicroPsi nothing; sheet 8.2);
//   - S0 headers, S5/S6 counts and unknown record types are skipped, as the
//     uKOS loader does (sheet 8.3);
//   - no acknowledgement is ever sent;
//   - each record's checksum and address range (user RAM, default
//     0x108000..0x13FFFF) are checked; on an error an "S: ..." line is
//     queued, the loader stops (state kFailed) and the caller goes back to
//     protocol mode with the rest of the bytes;
//   - the end record's entry must lie in user RAM too; then
//     "S: download terminated" is queued and the loader stops (kDone). The
//     caller starts the image (run sloader) or stores it (sfill).
// Feed() consumes bytes only up to the one that ends the download (or
// fails it); the rest belong to whoever reads the serial line next (the
// started program: sheet 8.2 says stray download bytes reach it).
//
// Output text. The sheet's K-II strings are uKOS's minus the trailing
// words and full stop (8.3). Chosen here:
//   banner   "S format Motorola loader mode"   (the exact line MicroPsi
//            waits for, 8.2; starts with "S format Motorola loader", the
//            prefix khep-flash looks for, 8.8)
//   success  "S: download terminated"          (MicroPsi, 8.2)
//   errors   "S: wrong checksum"               (uKOS, 8.3)
//            "S: out of memory"                (uKOS's out-of-range case)
//            "S: bad record"                   (ours: a non-hex character or
//                                               a record cut short; the
//                                               ROM's reaction is UNCERTAIN)
// every line ending in CR LF like the ROM banner (UNCERTAIN).
//
// Overlapping records simply overwrite earlier bytes, as a loader writing
// straight into RAM would. Records are parsed by khep::srec::StreamParser.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "khep/srec.hpp"

namespace khep::pil {

struct LoaderConfig {
  // User RAM the loader writes (kbios_codes.h KHEP_K2_LOAD_ADDR and
  // KHEP_K2_RAM_END; the end is UNCERTAIN, sheet 8.4).
  srec::AddressRange ram = srec::kUserRam;
  // uKOS rule (sheet 8.3): an address outside user RAM is first taken as an
  // offset from its start. Off by default: not seen on the Khepera II.
  bool offset_low_addresses = false;
};

// Exact output texts (each queued with CR LF).
inline constexpr char kLoaderBanner[] = "S format Motorola loader mode";
inline constexpr char kLoaderDone[] = "S: download terminated";
inline constexpr char kLoaderWrongChecksum[] = "S: wrong checksum";
inline constexpr char kLoaderOutOfMemory[] = "S: out of memory";
inline constexpr char kLoaderBadRecord[] = "S: bad record";

enum class LoaderState : uint8_t {
  kIdle,     // not started (Feed consumes nothing)
  kLoading,  // hunting for or reading records
  kDone,     // end record accepted: image() and entry() are valid
  kFailed,   // an error line was queued; error() says which
};

class SLoader {
 public:
  explicit SLoader(LoaderConfig config = {});

  // Enter loader mode: clear the image, queue the banner, state kLoading.
  void Start();

  // Feed serial bytes. Returns how many were consumed: all of them while
  // loading; when a byte completes the end record or fails the download,
  // consumption stops right after it. Nothing is consumed in kIdle, kDone
  // or kFailed.
  size_t Feed(const uint8_t* data, size_t len);
  // One byte; returns whether it was consumed.
  bool Feed(uint8_t byte) { return Feed(&byte, 1) == 1; }

  LoaderState state() const { return state_; }
  // Why the download failed (kOk unless kFailed).
  srec::Error error() const { return error_; }
  // The error line's text without CR LF, e.g. "S: wrong checksum".
  const std::string& error_line() const { return error_line_; }
  // Details for logs: record number and reason.
  const std::string& error_detail() const { return error_detail_; }

  // What was loaded so far (complete once kDone): sorted, merged segments
  // and, once kDone, the entry address.
  srec::Image image() const;
  uint32_t entry() const { return entry_; }
  // Records accepted (data and end), for progress and error messages.
  size_t records() const { return records_; }
  size_t data_bytes() const { return data_bytes_; }

  // Output bytes (banner, "S:" lines) not yet taken.
  std::string TakeOutput();
  bool has_output() const { return !out_.empty(); }

 private:
  void OnRecord(const srec::Record& r);
  void Fail(srec::Error e, const char* line, std::string detail);
  void Line(const char* text);

  LoaderConfig config_;
  LoaderState state_ = LoaderState::kIdle;
  srec::StreamParser parser_;
  srec::Error error_ = srec::Error::kOk;
  std::string error_line_;
  std::string error_detail_;
  // User RAM contents and which bytes were written.
  std::vector<uint8_t> ram_;
  std::vector<bool> loaded_;
  uint32_t entry_ = 0;
  size_t records_ = 0;
  size_t data_bytes_ = 0;
  std::string out_;
};

}  // namespace khep::pil
