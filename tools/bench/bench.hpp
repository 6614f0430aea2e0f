// khep-bench: benchmark programs (never timed assertions in tests). Each
// workload of ../shared/bench/WORKLOADS.md lives in its own bench_<name>.cpp
// and registers itself with KHEP_BENCH(name, "summary", fn); main.cpp
// dispatches `khep-bench <name> [args...]`.
#pragma once

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

namespace khep::bench {

// A benchmark entry point: argc/argv after the subcommand name; returns the
// process exit code (0 ok, 2 usage error, 1 failure).
using BenchFn = std::function<int(int argc, char** argv)>;

struct Registration {
  Registration(const char* name, const char* summary, BenchFn fn);
};

// Median, min and max of a sample (sorted copy); empty input gives zeros.
struct Stats {
  double median = 0, min = 0, max = 0;
  size_t runs = 0;
};
inline Stats Summarise(std::vector<double> v) {
  Stats s;
  s.runs = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

// Monotonic wall clock in microseconds, for benchmarks only.
inline double NowUs() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch()).count();
}

// CPU time consumed by the calling thread so far, in microseconds
// (CLOCK_THREAD_CPUTIME_ID), for benchmarks only. On a shared machine the
// wall clock also counts the time other processes held the core; this one
// does not (though cache and memory-bandwidth contention still show in it,
// and a hypervisor's steal time may still count). Quote it next to the wall
// time.
inline double ThreadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

// One timed interval on both clocks: start with Begin(), read with
// WallUs() / CpuUs() (microseconds since Begin()).
struct DualTimer {
  double wall0_us = 0, cpu0_us = 0;
  void Begin() {
    cpu0_us = ThreadCpuUs();
    wall0_us = NowUs();
  }
  double WallUs() const { return NowUs() - wall0_us; }
  double CpuUs() const { return ThreadCpuUs() - cpu0_us; }
};

}  // namespace khep::bench

#define KHEP_BENCH_CAT2(a, b) a##b
#define KHEP_BENCH_CAT(a, b) KHEP_BENCH_CAT2(a, b)
#define KHEP_BENCH(name, summary, fn) \
  static ::khep::bench::Registration KHEP_BENCH_CAT(kBenchReg_, __LINE__)(name, summary, fn)
