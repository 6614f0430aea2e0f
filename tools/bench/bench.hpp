// khep-bench: benchmark programs (never timed assertions in tests). Each
// workload of ../shared/bench/WORKLOADS.md lives in its own bench_<name>.cpp
// and registers itself with KHEP_BENCH(name, "summary", fn); main.cpp
// dispatches `khep-bench <name> [args...]`.
#pragma once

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
  s.median = v.size() % 2 ? v[v.size() / 2]
                          : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  return s;
}

// Monotonic wall clock in microseconds, for benchmarks only.
inline double NowUs() {
  using namespace std::chrono;
  return duration<double, std::micro>(steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace khep::bench

#define KHEP_BENCH_CAT2(a, b) a##b
#define KHEP_BENCH_CAT(a, b) KHEP_BENCH_CAT2(a, b)
#define KHEP_BENCH(name, summary, fn)                                \
  static ::khep::bench::Registration KHEP_BENCH_CAT(kBenchReg_, __LINE__)( \
      name, summary, fn)
