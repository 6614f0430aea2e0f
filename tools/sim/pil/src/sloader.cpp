#include "khep/pil/sloader.hpp"

#include <cstdio>
#include <utility>

namespace khep::pil {
namespace {

std::string Hex32(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%08X", static_cast<unsigned>(v));
  return b;
}

}  // namespace

SLoader::SLoader(LoaderConfig config) : config_(std::move(config)) {}

void SLoader::Start() {
  const size_t n = static_cast<size_t>(config_.ram.size());
  ram_.assign(n, 0);
  loaded_.assign(n, false);
  parser_.Reset();
  state_ = LoaderState::kLoading;
  error_ = srec::Error::kOk;
  error_line_.clear();
  error_detail_.clear();
  entry_ = 0;
  records_ = 0;
  data_bytes_ = 0;
  Line(kLoaderBanner);
}

void SLoader::Line(const char* text) {
  out_ += text;
  out_ += "\r\n";
}

void SLoader::Fail(srec::Error e, const char* line, std::string detail) {
  state_ = LoaderState::kFailed;
  error_ = e;
  error_line_ = line;
  error_detail_ = "record " + std::to_string(records_ + 1) + ": " + std::move(detail);
  Line(line);
}

size_t SLoader::Feed(const uint8_t* data, size_t len) {
  size_t i = 0;
  while (i < len && state_ == LoaderState::kLoading) {
    const srec::StreamParser::Result r = parser_.Feed(static_cast<char>(data[i++]));
    if (r == srec::StreamParser::Result::kRecord) {
      OnRecord(parser_.record());
    } else if (r == srec::StreamParser::Result::kError) {
      // uKOS skips records of any other type (sheet 8.3); the parser is
      // already hunting for the next 'S'.
      if (parser_.error() == srec::Error::kBadType) continue;
      if (parser_.error() == srec::Error::kBadChecksum) {
        Fail(parser_.error(), kLoaderWrongChecksum, parser_.detail());
      } else {
        Fail(parser_.error(), kLoaderBadRecord,
             std::string(srec::ErrorName(parser_.error())) + ": " + parser_.detail());
      }
    }
  }
  return i;
}

void SLoader::OnRecord(const srec::Record& r) {
  if (!r.is_data() && !r.is_end()) return;  // S0, S5, S6: skipped
  const srec::AddressRange& ram = config_.ram;
  uint32_t addr = r.address;
  const size_t n = r.is_data() ? r.data.size() : 0;
  const size_t check_n = r.is_data() ? n : 1;
  if (!ram.Contains(addr, check_n) && config_.offset_low_addresses &&
      uint64_t{addr} + ram.begin <= 0xFFFFFFFFu && ram.Contains(addr + ram.begin, check_n)) {
    addr += ram.begin;
  }
  if (!ram.Contains(addr, check_n)) {
    Fail(r.is_data() ? srec::Error::kAddressRange : srec::Error::kEntryRange, kLoaderOutOfMemory,
         (r.is_data() ? "data at " : "entry ") + Hex32(r.address) +
             (r.is_data() ? " + " + std::to_string(n) + " bytes" : std::string()) + " outside " +
             Hex32(ram.begin) + ".." + Hex32(static_cast<uint32_t>(ram.end - 1)));
    return;
  }
  records_++;
  if (r.is_end()) {
    entry_ = addr;
    state_ = LoaderState::kDone;
    Line(kLoaderDone);
    return;
  }
  const size_t off = addr - ram.begin;
  for (size_t k = 0; k < n; ++k) {
    ram_[off + k] = r.data[k];
    loaded_[off + k] = true;
  }
  data_bytes_ += n;
}

srec::Image SLoader::image() const {
  srec::Image img;
  size_t k = 0;
  while (k < loaded_.size()) {
    if (!loaded_[k]) {
      ++k;
      continue;
    }
    size_t e = k;
    while (e < loaded_.size() && loaded_[e]) ++e;
    img.Add(static_cast<uint32_t>(config_.ram.begin + k), ram_.data() + k, e - k);
    k = e;
  }
  if (state_ == LoaderState::kDone) img.entry = entry_;
  return img;
}

std::string SLoader::TakeOutput() {
  std::string s;
  s.swap(out_);
  return s;
}

}  // namespace khep::pil
