// After a download: the program's first output, decoded for the user.
//
// The khep firmware speaks binary frames (common/include/khep/proto.h)
// from its first instruction: HELLO, then INFO, then the TELEMETRY stream.
// The monitor decodes frames with khep::link's FrameDecoder and prints
// HELLO (versions, board, boot reason, schema hash compared with this
// build's), TEXT as text, and other messages as one line each, TELEMETRY
// and AMBIENT only the first few times. A program that is not ours (a
// K-Team demo printing ASCII) yields no frames; its bytes are then shown
// as escaped text by Finish().
//
// KTEST lines (the answer to SELF_TEST) are printed with the kernel call's
// name and the confidence of its function code from the board's table
// (firmware/hal/khepera2/kbios_codes.h), and tallied for SelfTestTally.
#ifndef KHEP_TOOLS_FLASH_MONITOR_HPP_
#define KHEP_TOOLS_FLASH_MONITOR_HPP_

#include <cstddef>
#include <cstdint>
#include <map>
#include <ostream>
#include <string>

#include "khep/link/protocol.hpp"

namespace khep::flash {

// What the KTEST lines of a self-test said, and whether it ended.
struct SelfTestTally {
  int ok = 0;
  int skipped = 0;
  int failed = 0;
  int guessed_called = 0;  // lines OK for a GUESSED code: to be checked by eye
  bool done = false;       // the DONE line came
  int32_t done_calls = 0;  // its count of lines before it
  bool acked = false;      // SELF_TEST's ACK came
  bool nacked = false;     // SELF_TEST was refused (NACK)
};

class ProgramMonitor {
 public:
  // out receives one line per printed frame; stream_lines is how many
  // TELEMETRY / AMBIENT frames are printed in full before only counting.
  explicit ProgramMonitor(std::ostream& out, int stream_lines = 1)
      : out_(out), stream_lines_(stream_lines) {}

  // Feeds received bytes; elapsed_ms (host time since the program started)
  // prefixes each printed line.
  void Feed(const uint8_t* data, size_t n, uint64_t elapsed_ms);

  // Prints the summary: frames by name, bad CRCs, bytes outside frames,
  // and the raw output as text when no frame was found.
  void Finish();

  bool saw_hello() const { return hello_seen_; }
  // INFO follows HELLO at boot: after it, the program takes commands.
  bool saw_info() const { return info_seen_; }
  const SelfTestTally& self_test() const { return self_test_; }
  // HELLO's protocol version and schema hash equal this build's.
  bool hello_matches() const { return hello_matches_; }
  size_t frames() const { return frames_; }
  size_t bytes() const { return bytes_; }

 private:
  void OnFrame(const ::khep_frame& f, uint64_t elapsed_ms);

  std::ostream& out_;
  int stream_lines_;
  link::FrameDecoder decoder_;
  std::map<std::string, size_t> counts_;
  std::string raw_;  // first bytes, for Finish() when no frames
  size_t frames_ = 0;
  size_t bytes_ = 0;
  bool hello_seen_ = false;
  bool info_seen_ = false;
  SelfTestTally self_test_;
  bool hello_matches_ = false;
};

// "khepera2", "sim", "fake" or "board N".
std::string BoardName(unsigned board);
// "power-on", "request" or "reason N".
std::string BootReasonName(unsigned reason);
// One KTEST line: the call's name and code confidence (CONFIRMED, INFERRED,
// GUESSED) from kbios_codes.h, status and result; IR block words (trap
// 0xFF, code 0x4300 + index) as such.
std::string DescribeKtest(const ::khep_ktest& k);
// One-line rendering of a HELLO, with the schema hash and version compared
// to this build's.
std::string DescribeHello(const ::khep_hello& h);

}  // namespace khep::flash

#endif  // KHEP_TOOLS_FLASH_MONITOR_HPP_
