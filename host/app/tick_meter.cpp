#include "khep/app/tick_meter.hpp"

#include <algorithm>
#include <cmath>

namespace khep::app {

TickMeter::TickMeter() : histogram_(kBuckets, 0) { f_.late_threshold_us = threshold_us_; }

void TickMeter::SetPeriodMs(uint32_t period_ms) {
  if (period_ms == 0) return;
  threshold_us_ = static_cast<uint64_t>(period_ms) * 1000u;
  f_.late_threshold_us = threshold_us_;
}

void TickMeter::OnTick(uint64_t read_us) {
  if (open_) f_.missed++;
  f_.ticks++;
  open_ = true;
  open_read_us_ = read_us;
}

void TickMeter::OnCommandWritten(uint64_t write_us) {
  if (!open_) return;
  open_ = false;
  // A write stamped before the read (a clock read out of order) is 0 us.
  const uint64_t us = write_us > open_read_us_ ? write_us - open_read_us_ : 0;
  histogram_[Bucket(us)]++;
  f_.commanded++;
  if (us > threshold_us_) f_.late++;
  f_.max_us = std::max(f_.max_us.value_or(0), us);
}

void TickMeter::Finish() {
  if (open_) f_.missed++;
  open_ = false;
}

size_t TickMeter::Bucket(uint64_t us) {
  if (us < kExactBelowUs) return static_cast<size_t>(us);
  int e = 63 - __builtin_clzll(us);  // 2^e <= us, e >= 10
  const int first = 63 - __builtin_clzll(kExactBelowUs);
  if (e - first >= kLevels) return kBuckets - 1;
  const int shift = e - first + 1;  // sub-bucket width 2^shift
  const uint64_t sub = (us >> shift) - kSubBuckets;
  return kExactBelowUs + static_cast<size_t>(e - first) * kSubBuckets + static_cast<size_t>(sub);
}

uint64_t TickMeter::LowerBoundUs(size_t bucket) {
  if (bucket < kExactBelowUs) return bucket;
  const size_t level = (bucket - kExactBelowUs) / kSubBuckets;
  const uint64_t sub = (bucket - kExactBelowUs) % kSubBuckets;
  return (static_cast<uint64_t>(kSubBuckets) + sub) << (level + 1);
}

// Nearest rank: the smallest latency with at least p of the samples at or
// below it (as the lower edge of its bucket, never above the maximum).
std::optional<uint64_t> TickMeter::Percentile(double p) const {
  if (f_.commanded == 0) return std::nullopt;
  const uint64_t rank = std::max<uint64_t>(
      1, static_cast<uint64_t>(std::ceil(p * static_cast<double>(f_.commanded))));
  uint64_t seen = 0;
  for (size_t b = 0; b < kBuckets; b++) {
    seen += histogram_[b];
    if (seen >= rank) return std::min(LowerBoundUs(b), *f_.max_us);
  }
  return f_.max_us;
}

TickFigures TickMeter::figures() const {
  TickFigures f = f_;
  f.p50_us = Percentile(0.50);
  f.p99_us = Percentile(0.99);
  return f;
}

}  // namespace khep::app
