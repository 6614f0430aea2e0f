// khep-bench: run one named workload, or list them.
#include <cstdio>
#include <cstring>
#include <map>
#include <new>
#include <string>

#include "bench.hpp"

namespace khep::bench {
namespace {
struct Entry {
  std::string summary;
  BenchFn fn;
};
std::map<std::string, Entry>& Registry() {
  static std::map<std::string, Entry> r;
  return r;
}
}  // namespace

Registration::Registration(const char* name, const char* summary, BenchFn fn) {
  Registry()[name] = Entry{summary, std::move(fn)};
}
}  // namespace khep::bench

static int BenchMain(int argc, char** argv) {
  auto& reg = khep::bench::Registry();
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::printf(
        "usage: khep-bench <workload> [options]\n"
        "Workloads are defined in shared/bench/WORKLOADS.md; each prints its\n"
        "parameters, the run count and median / min / max.\n\nworkloads:\n");
    for (auto& [name, e] : reg) std::printf("  %-8s %s\n", name.c_str(), e.summary.c_str());
    return argc < 2 ? 2 : 0;
  }
  auto it = reg.find(argv[1]);
  if (it == reg.end()) {
    std::fprintf(stderr, "khep-bench: unknown workload '%s' (khep-bench --help lists them)\n",
                 argv[1]);
    return 2;
  }
  return it->second.fn(argc - 2, argv + 2);
}

// No exception leaves main: what failed is named, with the documented exit
// code (2 bad input, 1 run-time failure).
int main(int argc, char** argv) {
  try {
    return BenchMain(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "khep-bench: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "khep-bench: failed: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "khep-bench: failed: an unknown exception\n");
    return 1;
  }
}
