// khepd's output files on a device that is full (/dev/full: every write
// fails with ENOSPC, as on a full disk) and on a real file: the failure is
// kept with the file's name and the errno text, what comes after it is
// dropped, and a good file holds exactly what was written.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "khep/app/output_file.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::app::OutputFile;

bool HasFull() { return access("/dev/full", W_OK) == 0; }

void test_full_device_fails_with_its_name(void** state) {
  (void)state;
  if (!HasFull()) skip();
  OutputFile f;
  std::string err;
  assert_true(f.Open("/dev/full", &err));
  f.stream() << "a line\n";
  assert_false(f.failed());  // still in the buffer
  assert_false(f.Flush());
  assert_true(f.failed());
  const std::string e = f.error();
  assert_string_equal(e.c_str(),
                      (std::string("/dev/full: write failed: ") + std::strerror(ENOSPC)).c_str());
  // More than the buffer after the failure: dropped, nothing grows.
  for (int i = 0; i < 1000; i++) f.stream() << "0123456789012345678901234567890123456789\n";
  assert_false(f.Close());
  assert_string_equal(f.error().c_str(), e.c_str());
}

void test_failure_seen_when_the_buffer_fills(void** state) {
  (void)state;
  if (!HasFull()) skip();
  OutputFile f;
  std::string err;
  assert_true(f.Open("/dev/full", &err));
  const std::string line(100, 'x');
  int lines = 0;
  while (!f.failed() && lines < 1000) {
    f.stream() << line << "\n";
    lines++;
  }
  assert_true(f.failed());
  assert_true(lines * 101 <= static_cast<int>(OutputFile::kBufferBytes) + 101);
}

void test_write_text_file_on_full_device(void** state) {
  (void)state;
  if (!HasFull()) skip();
  std::string err;
  assert_false(khep::app::WriteTextFile("/dev/full", "summary\n", &err));
  assert_true(err.find("/dev/full") != std::string::npos);
  assert_true(err.find(std::strerror(ENOSPC)) != std::string::npos);
  assert_false(khep::app::WriteTextFile("/nonexistent-dir/x.txt", "x", &err));
  assert_true(err.find("/nonexistent-dir/x.txt: cannot create") != std::string::npos);
}

void test_good_file_holds_what_was_written(void** state) {
  (void)state;
  char path[] = "/tmp/khep-outfile-XXXXXX";
  close(mkstemp(path));
  std::string expect;
  {
    OutputFile f;
    std::string err;
    assert_true(f.Open(path, &err));
    for (int i = 0; i < 500; i++) {
      const std::string line = "line " + std::to_string(i) + "\n";
      f.stream() << line;
      expect += line;
    }
    assert_true(f.Close());
    assert_true(f.error().empty());
  }
  std::ifstream in(path);
  std::stringstream got;
  got << in.rdbuf();
  assert_string_equal(got.str().c_str(), expect.c_str());
  std::string err;
  assert_true(khep::app::WriteTextFile(path, "short\n", &err));
  std::ifstream again(path);
  std::stringstream got2;
  got2 << again.rdbuf();
  assert_string_equal(got2.str().c_str(), "short\n");
  unlink(path);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_full_device_fails_with_its_name),
      cmocka_unit_test(test_failure_seen_when_the_buffer_fills),
      cmocka_unit_test(test_write_text_file_on_full_device),
      cmocka_unit_test(test_good_file_holds_what_was_written),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
