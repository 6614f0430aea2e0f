// Wall-clock timing of khepd's control ticks, measured only: nothing here
// feeds a decision (the pipeline runs on robot time, so a lockstep run and
// its replays stay bit-identical and send the same commands).
//
// A tick is one TELEMETRY frame the pipeline takes in an up session. Its
// command latency runs from the return of the read() that brought the
// frame's last byte to the return of the write() of the first command
// written after it, on the monotonic host clock (link::SerialLink's
// last_read_us() and last_command_write_us()).
//
// Late: a latency above the late threshold, the robot's telemetry period
// (20 ms unless the session's INFO says otherwise). A command written
// later than that reaches the robot after it has sent its next frame, so
// the robot drives a whole period on the previous command and khepd is
// answering a state that is already gone.
//
// Missed: a tick with no command written before the next tick (or the end
// of the run): the pipeline sent nothing for it (the wander and idle tasks
// command only on change; the mission commands every tick), the write
// failed, or the session ended first.
//
// Memory is fixed whatever the run's length: latencies go into a
// log-linear histogram (about 140 KB), exact below kExactBelowUs and within
// 1 part in kSubBuckets above it (2 ms in 1 s), up to 2^42 us (a latency
// above that counts as 2^42 us); the maximum is kept exactly.
#ifndef KHEP_HOST_APP_TICK_METER_HPP_
#define KHEP_HOST_APP_TICK_METER_HPP_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace khep::app {

struct TickFigures {
  uint64_t ticks = 0;      // TELEMETRY frames taken in an up session
  uint64_t commanded = 0;  // ticks answered by a written command (the latency samples)
  uint64_t late = 0;       // commanded ticks with a latency above late_threshold_us
  uint64_t missed = 0;     // ticks with no command written
  uint64_t late_threshold_us = 0;
  std::optional<uint64_t> p50_us;  // none without a commanded tick
  std::optional<uint64_t> p99_us;
  std::optional<uint64_t> max_us;
};

class TickMeter {
 public:
  TickMeter();

  static constexpr uint64_t kDefaultPeriodUs = 20000;
  static constexpr int kSubBuckets = 512;
  static constexpr uint64_t kExactBelowUs = 2 * kSubBuckets;

  // The late threshold, from the session's telemetry period (0: keep).
  void SetPeriodMs(uint32_t period_ms);
  // A tick whose frame's last byte was read at read_us. A tick still open
  // (no command written since it came) is missed.
  void OnTick(uint64_t read_us);
  // A command's write() returned at write_us: the open tick, if any, is
  // answered. Writes with no open tick (a second command, a retry) are not
  // ticks and change nothing.
  void OnCommandWritten(uint64_t write_us);
  // The run ended: a tick still open is missed.
  void Finish();

  TickFigures figures() const;

 private:
  // Bucket of a latency: exact below kExactBelowUs, then kSubBuckets per
  // power of two. LowerBoundUs() is the smallest latency of a bucket.
  static size_t Bucket(uint64_t us);
  static uint64_t LowerBoundUs(size_t bucket);
  std::optional<uint64_t> Percentile(double p) const;

  static constexpr int kLevels = 32;  // powers of two from kExactBelowUs
  static constexpr size_t kBuckets = kExactBelowUs + kLevels * kSubBuckets;
  std::vector<uint64_t> histogram_;  // kBuckets counts
  uint64_t threshold_us_ = kDefaultPeriodUs;
  bool open_ = false;
  uint64_t open_read_us_ = 0;
  TickFigures f_;
};

}  // namespace khep::app

#endif  // KHEP_HOST_APP_TICK_METER_HPP_
