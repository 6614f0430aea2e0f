// libFuzzer target for the .klog readers (host/log): KlogReader over the
// input's bytes, and what `khepd log info`, `khepd log export` and
// `khepd replay` do with the records (Summarise, the CSV and TUM exports,
// ReplayLink through the link's RecordAssembler). Seeded from the first
// kilobytes of a log recorded by a short simulated run (make_seeds.py).
// Contract checked: no crash, leak or undefined behaviour whatever the bytes;
// the reader returns at most one record per 20 bytes after the header and
// stays within the file; a second pass after Rewind() reads the same.
#include <cstddef>
#include <cstdint>
#include <ostream>
#include <streambuf>
#include <vector>

#include "fuzz_files.hpp"
#include "khep/log/export.hpp"
#include "khep/log/klog.hpp"
#include "khep/log/log_summary.hpp"
#include "khep/log/replay_link.hpp"

using khep::fuzz::Broken;

namespace {

// An ostream that drops what it is given.
class NullBuf : public std::streambuf {
 protected:
  int overflow(int c) override { return c; }
  std::streamsize xsputn(const char*, std::streamsize n) override { return n; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  khep::log::KlogReader reader;
  std::string error;
  if (!reader.OpenBytes(std::vector<uint8_t>(data, data + size), &error)) {
    if (error.empty()) Broken("OpenBytes refused a log without saying why");
    return 0;
  }
  uint64_t records = 0;
  while (std::optional<khep::link::Record> r = reader.Next()) {
    records++;
    if (reader.offset() > size) Broken("reader past the end of the log");
  }
  if (records * khep::log::kKlogRecordOverhead > size) Broken("more records than bytes allow");

  const khep::log::LogSummary s = khep::log::Summarise(reader);
  if (s.records != records) Broken("Summarise read a different number of records");
  const std::string text = khep::log::FormatSummary(s);
  if (khep::log::FormatSummary(khep::log::Summarise(reader)) != text)
    Broken("a second Summarise after Rewind differs");

  NullBuf null_buf;
  std::ostream null_out(&null_buf);
  (void)khep::log::ExportTelemetryCsv(reader, null_out);
  (void)khep::log::ExportFirmwareTum(reader, null_out);

  reader.Rewind();
  khep::log::ReplayLink replay(std::move(reader));
  uint64_t events = 0;
  while (replay.Poll(0)) {
    if (++events > records) Broken("replay gave more events than the log has records");
  }
  return 0;
}
