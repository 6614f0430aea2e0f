// The median round-trip time of a run. link::LinkStats keeps the count,
// min, max, sum and the last RTT only, so khepd's loop samples the last RTT
// whenever the count moves and keeps the newest kCapacity samples. When
// several RTTs land between two looks (one read brings several ACKs), only
// the last of them is sampled: the median is of sampled RTTs.
#ifndef KHEP_HOST_APP_RTT_WINDOW_HPP_
#define KHEP_HOST_APP_RTT_WINDOW_HPP_

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "khep/link/link.hpp"

namespace khep::app {

class RttWindow {
 public:
  static constexpr size_t kCapacity = 256;

  // Samples s.last_us when s.n has moved since the previous call.
  void Observe(const link::RttStats& s) {
    if (s.n == seen_n_) return;
    seen_n_ = s.n;
    if (s.n == 0) return;  // counters reset
    if (ring_.size() < kCapacity) {
      ring_.push_back(s.last_us);
    } else {
      ring_[next_] = s.last_us;
    }
    next_ = (next_ + 1) % kCapacity;
  }
  size_t size() const { return ring_.size(); }
  // Median of the samples (mean of the middle two for an even count).
  std::optional<double> median_us() const {
    if (ring_.empty()) return std::nullopt;
    std::vector<uint64_t> v = ring_;
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
    double m = static_cast<double>(v[mid]);
    if (v.size() % 2 == 0) {
      const uint64_t lower =
          *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
      m = (m + static_cast<double>(lower)) / 2.0;
    }
    return m;
  }

 private:
  std::vector<uint64_t> ring_;
  size_t next_ = 0;
  uint64_t seen_n_ = 0;
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_RTT_WINDOW_HPP_
