// host/io atomic file writes: a reader sees the old file or the whole new
// one; a failure leaves the target as it was, no temporary file behind, and
// a message that names the file.
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "khep/io/atomic_file.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::io::IoError;
using khep::io::WriteFileAtomically;

struct TempDir {
  TempDir() {
    char t[] = "/tmp/khep-atomic-XXXXXX";
    path = mkdtemp(t);
  }
  ~TempDir() {
    DIR* d = opendir(path.c_str());
    if (d) {
      while (dirent* e = readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") unlink((path + "/" + n).c_str());
      }
      closedir(d);
    }
    rmdir(path.c_str());
  }
  int Entries() const {
    int n = 0;
    DIR* d = opendir(path.c_str());
    while (dirent* e = readdir(d))
      n += std::string(e->d_name) != "." && std::string(e->d_name) != "..";
    closedir(d);
    return n;
  }
  std::string path;
};

std::string Read(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

bool Contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

void test_writes_and_replaces(void** state) {
  (void)state;
  TempDir dir;
  const std::string file = dir.path + "/summary.json";
  assert_true(WriteFileAtomically(file, std::string("first\n")).ok());
  assert_string_equal(Read(file).c_str(), "first\n");
  assert_true(WriteFileAtomically(file, std::string("second, longer\n")).ok());
  assert_string_equal(Read(file).c_str(), "second, longer\n");
  struct stat st {};
  assert_int_equal(stat(file.c_str(), &st), 0);
  assert_int_equal(st.st_mode & 0777, 0644);  // not mkstemp's 0600
  assert_int_equal(dir.Entries(), 1);         // no temporary left
}

void test_failed_write_leaves_the_old_file(void** state) {
  (void)state;
  TempDir dir;
  const std::string file = dir.path + "/map.png";
  assert_true(WriteFileAtomically(file, std::string("old")).ok());
  const IoError e = WriteFileAtomically(file, [](std::FILE* f) {
    std::fputs("half of a new", f);
    return false;  // the encoder gave up
  });
  assert_false(e.ok());
  assert_true(Contains(e.message, file + ": write failed"));
  assert_string_equal(Read(file).c_str(), "old");
  assert_int_equal(dir.Entries(), 1);
}

void test_missing_folder_names_the_file(void** state) {
  (void)state;
  TempDir dir;
  const std::string file = dir.path + "/no/such/folder/map.yaml";
  const IoError e = WriteFileAtomically(file, std::string("x"));
  assert_false(e.ok());
  assert_int_equal(e.errno_value, ENOENT);
  assert_true(Contains(e.message, file + ": cannot create a temporary file beside it: "));
  assert_int_equal(dir.Entries(), 0);
}

void test_full_disk_is_a_failure(void** state) {
  (void)state;
  // /dev/full accepts the open and fails every write with ENOSPC: the
  // folder cannot hold a temporary file there, so use a real folder and a
  // callback that writes through to /dev/full's error instead.
  TempDir dir;
  const std::string file = dir.path + "/khepd.klog";
  std::FILE* full = std::fopen("/dev/full", "wb");
  if (full == nullptr) fail_msg("/dev/full is missing: cannot run this case");
  const IoError e = WriteFileAtomically(file, [full](std::FILE*) {
    const bool ok = std::fputs("x", full) >= 0 && std::fflush(full) == 0;
    return ok;
  });
  std::fclose(full);
  assert_false(e.ok());
  assert_int_equal(e.errno_value, ENOSPC);
  assert_true(Contains(e.message, file + ": write failed: "));
  assert_int_equal(dir.Entries(), 0);
}

// A FIFO (as a device would) at the path is not replaced by a regular
// file, and nothing is left beside it.
void test_special_file_is_not_replaced(void** state) {
  (void)state;
  TempDir dir;
  const std::string file = dir.path + "/out.mcap";
  assert_int_equal(mkfifo(file.c_str(), 0600), 0);
  const IoError e = WriteFileAtomically(file, std::string("x"));
  assert_false(e.ok());
  assert_true(Contains(e.message, file + ": not a regular file"));
  struct stat st {};
  assert_int_equal(lstat(file.c_str(), &st), 0);
  assert_true(S_ISFIFO(st.st_mode));
  assert_int_equal(dir.Entries(), 1);
  unlink(file.c_str());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_writes_and_replaces),
      cmocka_unit_test(test_failed_write_leaves_the_old_file),
      cmocka_unit_test(test_missing_folder_names_the_file),
      cmocka_unit_test(test_full_disk_is_a_failure),
      cmocka_unit_test(test_special_file_is_not_replaced),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
