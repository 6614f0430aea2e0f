// The .klog writer on a file that cannot grow (a real file size limit,
// RLIMIT_FSIZE, as `ulimit -f` sets; writes past it fail with EFBIG the
// way a full disk fails them with ENOSPC): the log ends on its last whole
// record, the error names the file and the errno text, later records are
// dropped and counted, and the log reads back with no damage; a log
// continued by Append() loses its torn tail and nothing else. Its own
// executable: the limit is per process.
#include <signal.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "khep/log/klog.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::Record;
using khep::link::RecordKind;
using khep::log::KlogReader;
using khep::log::KlogWriter;

constexpr size_t kDataBytes = 30;
constexpr size_t kRecordBytes = khep::log::kKlogRecordOverhead + kDataBytes;

std::string TempPath() {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "/tmp/khep-klogfull-%d-XXXXXX", static_cast<int>(getpid()));
  int fd = mkstemp(buf);
  close(fd);
  unlink(buf);  // KlogWriter creates it (O_EXCL)
  return buf;
}

Record Rec(uint64_t i) {
  Record r;
  r.kind = RecordKind::kRxLine;
  r.host_us = i * 20000u;
  r.has_robot_t = true;
  r.robot_t_ms = static_cast<uint32_t>(i * 20u);
  r.data.assign(kDataBytes, static_cast<uint8_t>(i));
  return r;
}

off_t FileSize(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 ? st.st_size : -1;
}

// The file size limit for this process, lifted again when it goes out of
// scope (the soft limit only: the hard one stays).
struct FileSizeLimit {
  struct rlimit old;
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &old);
    struct rlimit lim = old;
    lim.rlim_cur = bytes;
    if (setrlimit(RLIMIT_FSIZE, &lim) != 0) fail_msg("setrlimit: %s", std::strerror(errno));
  }
  ~FileSizeLimit() { setrlimit(RLIMIT_FSIZE, &old); }
};

void test_write_fails_at_file_size_limit(void** state) {
  (void)state;
  signal(SIGXFSZ, SIG_IGN);  // as khepd does: the write fails instead
  const std::string path = TempPath();
  const size_t whole = 10;
  // Room for the header, 10 records and half of the 11th.
  const off_t limit =
      static_cast<off_t>(khep::log::kKlogHeaderLen + whole * kRecordBytes + kRecordBytes / 2);
  std::string err;
  KlogWriter w;
  {
    FileSizeLimit lim(static_cast<rlim_t>(limit));
    assert_true(w.Create(path, &err));
    w.SyncEvery(5);
    for (uint64_t i = 0; i < 25; i++) w.OnRecord(Rec(i));
    assert_true(w.failed());
    assert_false(w.ok());
    assert_int_equal(w.records(), whole);
    assert_int_equal(w.dropped_records(), 25 - whole);
    w.Close();
  }
  const std::string e = w.error();
  assert_true(e.find(path) != std::string::npos);
  assert_true(e.find(std::strerror(EFBIG)) != std::string::npos);
  assert_true(e.find("after 10 records") != std::string::npos);
  // The half record that fitted was cut off again.
  assert_int_equal(FileSize(path), khep::log::kKlogHeaderLen + whole * kRecordBytes);
  KlogReader r;
  assert_true(r.Open(path, &err));
  uint64_t n = 0;
  while (std::optional<Record> got = r.Next()) {
    assert_true(got->data == Rec(n).data);
    n++;
  }
  assert_int_equal(n, whole);
  assert_int_equal(r.damage().torn_tail_bytes, 0);
  assert_int_equal(r.damage().corrupt_records, 0);
  unlink(path.c_str());
}

// A record that is refused is not written later: the log has no hole even
// when room comes back (here: the limit lifted).
void test_no_record_after_a_failure(void** state) {
  (void)state;
  signal(SIGXFSZ, SIG_IGN);
  const std::string path = TempPath();
  std::string err;
  KlogWriter w;
  {
    FileSizeLimit lim(khep::log::kKlogHeaderLen + 3 * kRecordBytes);
    assert_true(w.Create(path, &err));
    for (uint64_t i = 0; i < 4; i++) w.OnRecord(Rec(i));
  }
  for (uint64_t i = 4; i < 8; i++) w.OnRecord(Rec(i));
  w.Close();
  assert_true(w.failed());
  assert_int_equal(w.records(), 3);
  assert_int_equal(w.dropped_records(), 5);
  assert_int_equal(FileSize(path), khep::log::kKlogHeaderLen + 3 * kRecordBytes);
  unlink(path.c_str());
}

// With the sync thread running and no fault, every record is there.
void test_sync_thread_keeps_every_record(void** state) {
  (void)state;
  const std::string path = TempPath();
  std::string err;
  KlogWriter w;
  assert_true(w.Create(path, &err));
  w.SyncEvery(1);
  for (uint64_t i = 0; i < 200; i++) {
    w.OnRecord(Rec(i));
    if (i % 50 == 0) usleep(3000);
  }
  w.Close();
  assert_false(w.failed());
  assert_true(w.error().empty());
  KlogReader r;
  assert_true(r.Open(path, &err));
  uint64_t n = 0;
  while (r.Next()) n++;
  assert_int_equal(n, 200);
  unlink(path.c_str());
}

// A log to continue (khepd run --resume) with a torn tail: Append() cuts
// it off, and the reader sees the old records and then the new ones, no
// damage.
void test_append_after_a_torn_tail(void** state) {
  (void)state;
  const std::string path = TempPath();
  std::string err;
  {
    KlogWriter w;
    assert_true(w.Create(path, &err));
    for (uint64_t i = 0; i < 5; i++) w.OnRecord(Rec(i));
  }
  {
    // Half a record, as a crash mid-write would leave it.
    FILE* f = std::fopen(path.c_str(), "ab");
    const std::vector<uint8_t> half(kRecordBytes / 2, 0x5a);
    std::fwrite(half.data(), 1, half.size(), f);
    std::fclose(f);
  }
  KlogReader before;
  assert_true(before.Open(path, &err));
  uint64_t whole = 0;
  while (before.Next()) whole = before.offset();
  assert_int_equal(before.damage().torn_tail_bytes, kRecordBytes / 2);
  KlogWriter w;
  assert_true(w.Append(path, whole, &err));
  for (uint64_t i = 5; i < 9; i++) w.OnRecord(Rec(i));
  w.Close();
  assert_false(w.failed());
  KlogReader r;
  assert_true(r.Open(path, &err));
  uint64_t n = 0;
  while (std::optional<Record> got = r.Next()) {
    assert_true(got->data == Rec(n).data);
    n++;
  }
  assert_int_equal(n, 9);
  assert_int_equal(r.damage().torn_tail_bytes, 0);
  assert_int_equal(r.damage().corrupt_records, 0);
  // A log that is not there is not made up.
  KlogWriter none;
  assert_false(none.Append(path + ".missing", whole, &err));
  assert_true(err.find(path + ".missing") != std::string::npos);
  unlink(path.c_str());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_write_fails_at_file_size_limit),
      cmocka_unit_test(test_no_record_after_a_failure),
      cmocka_unit_test(test_sync_thread_keeps_every_record),
      cmocka_unit_test(test_append_after_a_torn_tail),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
