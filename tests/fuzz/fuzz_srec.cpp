// libFuzzer target for the S-record reader (tools/srec: khep-flash's file
// check and the simulator's S-loader): Validate over the input as a file,
// ParseLine on each line and StreamParser fed one character at a time, as
// a loader reads the serial stream. Contract checked:
//  - nothing throws (srec.hpp: only std::bad_alloc, which ASan reports);
//  - a file Validate accepts loads an image within the allowed range, and
//    writing that image as S-records and validating them again gives the
//    same bytes and entry address;
//  - the stream parser delivers only records ParseLine accepts too.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_files.hpp"
#include "khep/srec.hpp"

using khep::fuzz::Broken;
namespace srec = khep::srec;

namespace {

bool SameImage(const srec::Image& a, const srec::Image& b) {
  if (a.entry != b.entry || a.segments().size() != b.segments().size()) return false;
  for (size_t i = 0; i < a.segments().size(); ++i) {
    if (a.segments()[i].address != b.segments()[i].address ||
        a.segments()[i].bytes != b.segments()[i].bytes)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const srec::FileReport rep = srec::Validate(text);
  if (rep.ok()) {
    const srec::Image& img = rep.image;
    if (img.empty()) Broken("a valid file loads nothing");
    if (!srec::kUserRam.Contains(img.low(), 1) || img.high_end() > srec::kUserRam.end)
      Broken("a valid file loads bytes outside user RAM");
    std::string again;
    for (const std::string& line : srec::WriteImage(img)) again += line + "\n";
    const srec::FileReport rep2 = srec::Validate(again);
    if (!rep2.ok()) Broken("the image of a valid file, written again, does not validate");
    if (!SameImage(img, rep2.image)) Broken("the image written again loads different bytes");
  }
  for (const srec::Issue& e : rep.errors) (void)srec::ToString(e);
  for (const srec::Issue& w : rep.warnings) (void)srec::ToString(w);

  srec::StreamParser stream;
  for (char c : text) {
    if (stream.Feed(c) != srec::StreamParser::Result::kRecord) continue;
    const srec::Record& r = stream.record();
    const int ab = srec::AddressBytes(r.type);
    if (ab < 0) Broken("stream record of a reserved type");
    const std::string line = srec::FormatRecord(r.type, r.address, r.data.data(), r.data.size());
    if (line.empty() || !srec::ParseLine(line).ok())
      Broken("a stream record that ParseLine refuses once formatted");
  }
  return 0;
}
