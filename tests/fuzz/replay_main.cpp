// The saved regression inputs of one fuzz target, replayed without
// libFuzzer: this main() calls the target's LLVMFuzzerTestOneInput once per
// file, so the gcc builds (host, and sanitize with ASan + UBSan) run every
// input that once crashed, hung or broke a contract, with no clang needed.
// A broken contract aborts; a hang ends at the ctest timeout.
//
//   fuzz_<name>_regressions <regression dir> <name>
// replays every file named fuzz_<name>-* below <regression dir>.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

void Find(const std::string& dir, const std::string& prefix, std::vector<std::string>* out) {
  DIR* d = opendir(dir.c_str());
  if (!d) return;
  while (const dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n == "." || n == "..") continue;
    const std::string p = dir + "/" + n;
    struct stat st;
    if (stat(p.c_str(), &st) != 0) continue;
    if (S_ISDIR(st.st_mode))
      Find(p, prefix, out);
    else if (S_ISREG(st.st_mode) && n.compare(0, prefix.size(), prefix) == 0)
      out->push_back(p);
  }
  closedir(d);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s REGRESSION_DIR NAME\n", argv[0]);
    return 2;
  }
  std::vector<std::string> files;
  Find(argv[1], std::string("fuzz_") + argv[2] + "-", &files);
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "%s: cannot open\n", f.c_str());
      return 1;
    }
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
    std::printf("replaying %s (%zu bytes)\n", f.c_str(), bytes.size());
    std::fflush(stdout);
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  }
  std::printf("fuzz_%s: %zu regression inputs replayed, all pass\n", argv[2], files.size());
  return 0;
}
