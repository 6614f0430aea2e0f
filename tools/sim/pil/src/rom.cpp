#include "khep/pil/rom.hpp"

#include <algorithm>
#include <utility>

namespace khep::pil {
namespace {

constexpr size_t kMaxLine = 128;  // as the letter emulator's line limit

const char* const kWords[] = {"run sloader",    "sfill",   "flash E", "flash W",
                              "run user-flash", "restart", "list"};

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return std::string();
  const size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace

Rom::Rom(LoaderConfig config, Forward forward)
    : forward_(std::move(forward)), loader_(std::move(config)) {}

void Rom::Queue(const std::string& s) { tx_.insert(tx_.end(), s.begin(), s.end()); }

void Rom::DrainLoader() { Queue(loader_.TakeOutput()); }

void Rom::Reset() {
  mode_ = RomMode::kProtocol;
  line_.clear();
  line_overflow_ = false;
}

srec::Image Rom::TakeProgram() {
  srec::Image p = std::move(program_);
  program_ = srec::Image{};
  return p;
}

RomEvent Rom::Feed(uint8_t byte) {
  consumed_ = true;
  switch (mode_) {
    case RomMode::kRunning:
      consumed_ = false;
      return RomEvent::kNone;
    case RomMode::kLoader:
    case RomMode::kFill: {
      (void)loader_.Feed(byte);
      DrainLoader();
      if (loader_.state() == LoaderState::kFailed) {
        mode_ = RomMode::kProtocol;
      } else if (loader_.state() == LoaderState::kDone) {
        if (mode_ == RomMode::kFill) {
          fill_ = loader_.image();
          mode_ = RomMode::kProtocol;
        } else {
          program_ = loader_.image();
          mode_ = RomMode::kRunning;
          return RomEvent::kStart;
        }
      }
      return RomEvent::kNone;
    }
    case RomMode::kProtocol:
      break;
  }
  if (byte == '\r' || byte == '\n') {
    RomEvent ev = RomEvent::kNone;
    bool word = false;
    if (!line_overflow_ && !line_.empty()) ev = Line(&word);
    // Empty, forwarded and overlong lines: the terminator goes along.
    if (!word) Queue(forward_(byte));
    line_.clear();
    line_overflow_ = false;
    return ev;
  }
  if (line_.size() >= kMaxLine) {
    // Too long for a word command: hand everything to the letter emulator.
    if (!line_overflow_) {
      for (char c : line_) Queue(forward_(static_cast<uint8_t>(c)));
      line_overflow_ = true;
    }
    Queue(forward_(byte));
    return RomEvent::kNone;
  }
  line_.push_back(static_cast<char>(byte));
  return RomEvent::kNone;
}

// A complete line in protocol mode: a word command, or forwarded.
RomEvent Rom::Line(bool* word) {
  const std::string w = Trim(line_);
  *word = std::find_if(std::begin(kWords), std::end(kWords),
                       [&](const char* k) { return w == k; }) != std::end(kWords);
  if (!*word) {
    for (char c : line_) Queue(forward_(static_cast<uint8_t>(c)));
    return RomEvent::kNone;
  }
  if (w == "run sloader" || w == "sfill") {
    mode_ = w == "sfill" ? RomMode::kFill : RomMode::kLoader;
    loader_.Start();
    DrainLoader();
  } else if (w == "flash E") {
    flash_ = srec::Image{};
  } else if (w == "flash W") {
    flash_ = fill_;
  } else if (w == "run user-flash") {
    if (flash_.empty()) {
      Queue(std::string(kRomNoFlashProgram) + "\r\n");
    } else {
      program_ = flash_;
      mode_ = RomMode::kRunning;
      return RomEvent::kStart;
    }
  } else if (w == "restart") {
    Reset();
    return RomEvent::kRestart;
  } else if (w == "list") {
    std::string s;
    for (const char* k : kWords) s += std::string(k) + "\r\n";
    Queue(s);
  }
  return RomEvent::kNone;
}

size_t Rom::PopTx(uint8_t* buf, size_t cap) {
  const size_t n = std::min(cap, tx_.size());
  std::copy(tx_.begin(), tx_.begin() + static_cast<long>(n), buf);
  tx_.erase(tx_.begin(), tx_.begin() + static_cast<long>(n));
  return n;
}

}  // namespace khep::pil
