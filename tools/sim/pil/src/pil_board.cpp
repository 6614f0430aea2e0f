#include "khep/pil/pil_board.hpp"

#include <algorithm>
#include <cstdio>

namespace khep::pil {
namespace {

constexpr uint32_t kTickMs = 10;  // firmware tick (khep/robot.h)
constexpr uint32_t kPage = 0x1000;

std::string Hex(uint64_t v) {
  char b[24];
  std::snprintf(b, sizeof(b), "0x%08llX", static_cast<unsigned long long>(v));
  return b;
}

}  // namespace

PilBoard::PilBoard(PilConfig config) : config_(std::move(config)) {}
PilBoard::~PilBoard() = default;

bool PilBoard::Load(const srec::Image& image, uint32_t start_ms, std::string* err) {
  bios_.reset();
  cpu_ = std::make_unique<Cpu>();
  ResetTickStats();
  fault_.clear();
  if (!image.entry) {
    *err = "image has no entry address (no end record)";
    return false;
  }
  if (config_.ram_begin % kPage || config_.ram_end % kPage ||
      config_.ram_end <= config_.ram_begin) {
    *err = "RAM bounds must be 4 KiB aligned";
    return false;
  }
  if (!cpu_->Open(err) || !cpu_->Map(kRomBase, kRomSize, kCpuRead | kCpuExec, err) ||
      !cpu_->Map(config_.ram_begin, config_.ram_end - config_.ram_begin, kCpuAll, err)) {
    cpu_.reset();
    return false;
  }
  for (const srec::Segment& s : image.segments()) {
    if (s.address < config_.ram_begin || s.end() > config_.ram_end ||
        !cpu_->Write(s.address, s.bytes.data(), s.bytes.size())) {
      *err = "segment " + Hex(s.address) + " + " + std::to_string(s.bytes.size()) +
             " bytes outside emulated RAM";
      cpu_.reset();
      return false;
    }
  }
  bios_ = std::make_unique<Bios>(cpu_.get(), config_.bios);
  if (!bios_->Boot(*image.entry, config_.stack_top, config_.initial_sr, start_ms, err)) {
    bios_.reset();
    cpu_.reset();
    return false;
  }
  return true;
}

bool PilBoard::LoadFile(const std::string& path, uint32_t start_ms, std::string* err) {
  const srec::FileReport r = srec::ValidateFile(path);
  if (!r.ok()) {
    *err = path + ": " + srec::ToString(r.errors.front());
    return false;
  }
  return Load(r.image, start_ms, err);
}

void PilBoard::SetInputs(const PilInputs& in) {
  if (bios_) bios_->set_inputs(in);
}

size_t PilBoard::PushRx(const uint8_t* buf, size_t len) {
  return bios_ ? bios_->PushRx(buf, len) : 0;
}

size_t PilBoard::PopTx(uint8_t* buf, size_t cap) { return bios_ ? bios_->PopTx(buf, cap) : 0; }

size_t PilBoard::TxPending() const { return bios_ ? bios_->TxPending() : 0; }

void PilBoard::Account(uint32_t now_ms) {
  const uint64_t w = now_ms / kTickMs;
  if (!window_open_) {
    window_ = w;
    window_start_ = cpu_->instructions();
    window_open_ = true;
    return;
  }
  if (w == window_) return;
  // RunUntil(now_ms) has not run yet: everything so far belongs to window_.
  const uint64_t n = cpu_->instructions() - window_start_;
  ticks_.min = ticks_.windows == 0 ? n : std::min(ticks_.min, n);
  ticks_.max = std::max(ticks_.max, n);
  ticks_.sum += n;
  ticks_.windows++;
  if (tick_log_.size() < config_.window_log_cap) tick_log_.push_back(static_cast<uint32_t>(n));
  window_ = w;
  window_start_ = cpu_->instructions();
}

bool PilBoard::RunUntil(uint32_t now_ms) {
  if (!bios_) return false;
  Account(now_ms);
  return bios_->RunUntil(now_ms);
}

void PilBoard::ResetTickStats() {
  ticks_ = TickStats{};
  tick_log_.clear();
  window_open_ = false;
}

uint64_t PilBoard::TickPercentile(double p) const {
  if (tick_log_.empty()) return 0;
  std::vector<uint32_t> v = tick_log_;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  return v[static_cast<size_t>(pos + 0.5)];
}

int16_t PilBoard::cmd_left() const { return bios_ && !bios_->faulted() ? bios_->cmd_left() : 0; }
int16_t PilBoard::cmd_right() const { return bios_ && !bios_->faulted() ? bios_->cmd_right() : 0; }
bool PilBoard::led(int k) const { return bios_ ? bios_->led(k) : false; }
bool PilBoard::faulted() const { return !bios_ || bios_->faulted(); }
const std::string& PilBoard::fault() const {
  static const std::string kNone = "no program loaded";
  if (bios_) return bios_->fault();
  return fault_.empty() ? kNone : fault_;
}
uint64_t PilBoard::instructions() const { return cpu_ ? cpu_->instructions() : 0; }
uint64_t PilBoard::blocks() const { return cpu_ ? cpu_->blocks() : 0; }

}  // namespace khep::pil
