// Helpers for the libFuzzer targets whose reader opens files by name (the
// world, the map): one fuzz input holds several files, and they are written
// into a private temporary folder before each run.
//
// An input is the files' bytes joined by kFileSeparator, in the order the
// target names them (world YAML, map YAML, image). The separator is a YAML
// comment line, so a mutated one still leaves valid YAML around it.
#ifndef KHEP_TESTS_FUZZ_FUZZ_FILES_HPP_
#define KHEP_TESTS_FUZZ_FUZZ_FILES_HPP_

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

namespace khep::fuzz {

inline constexpr std::string_view kFileSeparator = "\n#khep-fuzz-next-file\n";

// The input cut at the first (max_files - 1) separators; the last part
// keeps any later separator as data (an image may hold one).
inline std::vector<std::string_view> SplitFiles(const uint8_t* data, size_t size,
                                                size_t max_files) {
  std::string_view in(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_files) {
    const size_t at = in.find(kFileSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(in.substr(0, at));
    in.remove_prefix(at + kFileSeparator.size());
  }
  parts.push_back(in);
  return parts;
}

// A folder made once per fuzzer process (under $TMPDIR) and removed, with
// the files written into it, when the process exits normally.
class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/khep-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("khep fuzz: mkdtemp");
      std::abort();
    }
    path_ = pattern;
  }
  ~TempDir() {
    for (const std::string& f : written_) ::unlink(f.c_str());
    ::rmdir(path_.c_str());
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  // Replaces file name in the folder with bytes and returns its path. A
  // failed write aborts: it is the harness that failed, not the reader.
  std::string Write(const std::string& name, std::string_view bytes) {
    const std::string p = path_ + "/" + name;
    const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) {
      std::perror(p.c_str());
      std::abort();
    }
    size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n <= 0) {
        std::perror(p.c_str());
        std::abort();
      }
      done += static_cast<size_t>(n);
    }
    ::close(fd);
    Remember(p);
    return p;
  }
  // Removes file name (an input with fewer parts leaves no stale file).
  void Remove(const std::string& name) { ::unlink((path_ + "/" + name).c_str()); }
  // A path in the folder the reader itself may create (SaveMapYaml).
  std::string PathOf(const std::string& name) {
    const std::string p = path_ + "/" + name;
    Remember(p);
    return p;
  }
  const std::string& path() const { return path_; }

 private:
  void Remember(const std::string& p) {
    for (const std::string& f : written_)
      if (f == p) return;
    written_.push_back(p);
  }

  std::string path_;
  std::vector<std::string> written_;
};

// A contract the reader broke: print it and abort, which libFuzzer reports
// as a crash with the input that caused it.
[[noreturn]] inline void Broken(const char* what) {
  std::fprintf(stderr, "khep fuzz: contract broken: %s\n", what);
  std::abort();
}

}  // namespace khep::fuzz

#endif  // KHEP_TESTS_FUZZ_FUZZ_FILES_HPP_
