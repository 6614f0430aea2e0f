// The .klog: records round-trip, bad headers are refused with the file
// named, a torn tail is skipped at every cut of the last record, a corrupt
// record mid-file is skipped, two logs concatenated are reported as such
// and the damage list stays bounded, ReplayLink stops at the shutdown mark, and
// log info / export count and format what is there; the operator's key
// records round-trip and older readers' view of them (an unknown event) is
// kept; a v1 log encoded by hand from the documented layout, without any
// key record, still reads.
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "khep/link/protocol.hpp"
#include "khep/log/export.hpp"
#include "khep/log/input_record.hpp"
#include "khep/log/klog.hpp"
#include "khep/log/log_summary.hpp"
#include "khep/log/replay_link.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::link::Record;
using khep::link::RecordKind;
using khep::log::KlogReader;
using khep::log::KlogWriter;

std::string TempPath(const char* stem) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "/tmp/khep-%s-%d-XXXXXX", stem, static_cast<int>(getpid()));
  int fd = mkstemp(buf);
  close(fd);
  unlink(buf);  // KlogWriter creates it (O_EXCL)
  return buf;
}

std::vector<uint8_t> ReadAll(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

Record FrameRecord(RecordKind kind, const khep::link::Message& m, uint8_t seq, uint64_t host_us) {
  khep::link::EncodedFrame f = khep::link::Encode(m, seq);
  Record r;
  r.kind = kind;
  r.host_us = host_us;
  if (std::optional<uint32_t> t = khep::link::MessageTime(m)) {
    r.has_robot_t = true;
    r.robot_t_ms = *t;
  }
  r.data.assign(f.data(), f.data() + f.size);
  return r;
}

// A plausible session: config, HELLO, INFO, session up, n TELEMETRY at 50 Hz
// with a SET_SPEED after every 5th, a stats record, the shutdown marks.
std::vector<Record> Session(int n) {
  std::vector<Record> v;
  v.push_back(khep::link::MakeTextEvent(khep::link::EventType::kConfig, "link:\n  baud: 115200\n"));
  khep_hello hello = {KHEP_PROTO_VERSION, 0x0100, KHEP_SCHEMA_HASH, KHEP_BOARD_SIM,
                      KHEP_BOOT_REQUEST};
  khep_info info = {53000, 80000, 500, 127, 8, 20, 1, 5, 10, 8};
  v.push_back(FrameRecord(RecordKind::kRxFrame, hello, 0, 1000));
  v.push_back(FrameRecord(RecordKind::kRxFrame, info, 1, 1100));
  khep::link::SessionUp up;
  up.hello = hello;
  up.info = info;
  v.push_back(khep::link::MakeSessionUpRecord(up));
  for (int i = 0; i < n; i++) {
    khep_telemetry t{};
    t.t_ms = 5000 + 20u * static_cast<uint32_t>(i);
    t.left_pulses = i * 3;
    t.right_pulses = i * 3;
    t.x_um = i * 240;
    v.push_back(
        FrameRecord(RecordKind::kRxFrame, t, static_cast<uint8_t>(2 + i), 2000u + 20000u * i));
    if (i % 5 == 4) {
      v.push_back(FrameRecord(RecordKind::kTxFrame, khep_set_speed{3, 3}, static_cast<uint8_t>(i),
                              2000u + 20000u * i + 50));
    }
  }
  v.push_back(khep::link::MakeTextEvent(
      khep::link::EventType::kStats,
      "rx_bad_crc=2 nacks=1 rtt_n=4 rtt_min_us=900 rtt_mean_us=1000 rtt_max_us=1200"));
  v.push_back(khep::link::MakeShutdownRecord(khep::link::ShutdownPhase::kBegin));
  v.push_back(khep::link::MakeShutdownRecord(khep::link::ShutdownPhase::kConfirmed));
  return v;
}

std::string WriteLog(const std::vector<Record>& recs) {
  std::string path = TempPath("klog");
  KlogWriter w;
  std::string err;
  if (!w.Create(path, &err)) fail_msg("%s", err.c_str());
  for (const Record& r : recs) w.OnRecord(r);
  w.Close();
  return path;
}

bool Same(const Record& a, const Record& b) {
  return a.kind == b.kind && a.host_us == b.host_us && a.has_robot_t == b.has_robot_t &&
         a.robot_t_ms == b.robot_t_ms && a.data == b.data;
}

void test_records_roundtrip(void** state) {
  (void)state;
  std::vector<Record> recs = Session(50);
  std::string path = WriteLog(recs);
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  assert_int_equal(r.header().proto_version, KHEP_PROTO_VERSION);
  assert_int_equal(r.header().schema_hash, KHEP_SCHEMA_HASH);
  assert_true(r.header().start_unix_us > 1600000000000000ull);
  size_t i = 0;
  while (std::optional<Record> got = r.Next()) {
    assert_true(i < recs.size());
    assert_true(Same(*got, recs[i]));
    i++;
  }
  assert_int_equal(i, recs.size());
  assert_int_equal(r.damage().torn_tail_bytes, 0);
  // A log is never overwritten.
  KlogWriter again;
  assert_false(again.Create(path, &err));
  unlink(path.c_str());
}

void test_bad_header_is_refused(void** state) {
  (void)state;
  std::vector<uint8_t> good = khep::log::EncodeHeader(khep::log::KlogHeader{});
  std::string err;
  KlogReader r;
  assert_true(r.OpenBytes(good, &err));
  std::vector<uint8_t> bad = good;
  bad[0] = 'X';
  assert_false(r.OpenBytes(bad, &err));
  assert_true(err.find("not a .klog") != std::string::npos);
  bad = good;
  bad[8] = 9;  // format version 9
  assert_false(r.OpenBytes(bad, &err));
  assert_true(err.find("format version 9") != std::string::npos);
  bad = good;
  bad[20] ^= 1;  // covered by the header CRC
  assert_false(r.OpenBytes(bad, &err));
  assert_true(err.find("corrupt") != std::string::npos);
  assert_false(r.Open("/tmp/khep-no-such-log.klog", &err));
  assert_true(err.find("/tmp/khep-no-such-log.klog") != std::string::npos);
}

void test_torn_tail_at_every_offset(void** state) {
  (void)state;
  // Once with an event record last, once with a TX frame last.
  for (int variant = 0; variant < 2; variant++) {
    std::vector<Record> recs = Session(10);
    if (variant == 1) recs.resize(recs.size() - 3);
    std::string path = WriteLog(recs);
    std::vector<uint8_t> full = ReadAll(path);
    unlink(path.c_str());
    size_t last = khep::log::EncodeRecord(recs.back()).size();
    size_t start = full.size() - last;
    unsigned cuts = 0;
    for (size_t cut = start; cut < full.size(); cut++) {
      KlogReader r;
      std::string err;
      assert_true(r.OpenBytes(
          std::vector<uint8_t>(full.begin(), full.begin() + static_cast<long>(cut)), &err));
      size_t n = 0;
      while (std::optional<Record> got = r.Next()) {
        assert_true(Same(*got, recs[n]));
        n++;
      }
      assert_int_equal(n, recs.size() - 1);
      assert_int_equal(r.damage().torn_tail_bytes, cut - start);
      assert_int_equal(r.damage().corrupt_records, 0);
      cuts++;
    }
    std::printf(
        "torn tail: %u cuts of a %zu-byte last record, all earlier records read every time\n", cuts,
        last);
  }
}

void test_corrupt_record_mid_file_is_skipped(void** state) {
  (void)state;
  std::vector<Record> recs = Session(10);
  std::string path = WriteLog(recs);
  std::vector<uint8_t> bytes = ReadAll(path);
  unlink(path.c_str());
  // Flip a payload byte of the 6th record.
  size_t off = khep::log::kKlogHeaderLen;
  for (int i = 0; i < 5; i++) off += khep::log::EncodeRecord(recs[i]).size();
  bytes[off + 20] ^= 0x40;
  KlogReader r;
  std::string err;
  assert_true(r.OpenBytes(bytes, &err));
  std::vector<Record> got;
  while (std::optional<Record> g = r.Next()) got.push_back(*g);
  assert_int_equal(got.size(), recs.size() - 1);
  assert_true(Same(got[4], recs[4]));
  assert_true(Same(got[5], recs[6]));
  assert_int_equal(r.damage().corrupt_records, 1);
  assert_int_equal(r.damage().corrupt_bytes, khep::log::EncodeRecord(recs[5]).size());
}

// RangeCrc gives Crc32 of every stretch asked, in the scan's order (a
// never smaller) and out of it, short and long, at the ends of the bytes.
void test_range_crc_is_crc32(void** state) {
  (void)state;
  std::vector<uint8_t> bytes(300000);
  uint32_t x = 12345;
  for (uint8_t& b : bytes) {
    x = x * 1103515245u + 12345u;
    b = static_cast<uint8_t>(x >> 16);
  }
  khep::log::RangeCrc range(bytes);
  auto check = [&](size_t a, size_t b) {
    assert_int_equal(range.Of(a, b), khep::log::Crc32(bytes.data() + a, b - a));
  };
  for (size_t a = 0; a < bytes.size() - 70000; a += 997 + a % 13) {
    check(a, a);
    check(a, a + 1);
    check(a, a + 1 + a % 65541);
  }
  check(10, 20);           // behind: starts afresh
  check(0, bytes.size());  // longer than the shifts: plain CRC
  check(bytes.size() - 5, bytes.size());
  assert_int_equal(range.Of(5, bytes.size() + 1), 0);  // outside
}

// Bytes that look like a 64 kB record at every fourth offset (ff ff 01 00
// repeated) between two runs of good records: the records on both sides
// are read and the stretch is one skip. Before RangeCrc this file of 1 MB
// took `khepd log info` 46 s of CPU (a 64 kB CRC per offset).
void test_fake_record_headers_resync(void** state) {
  (void)state;
  std::vector<Record> recs = Session(10);
  std::string path = WriteLog(recs);
  std::vector<uint8_t> one = ReadAll(path);
  unlink(path.c_str());
  std::vector<uint8_t> bytes = one;
  const size_t fake_from = bytes.size();
  for (int i = 0; i < (1 << 18); i++) bytes.insert(bytes.end(), {0xff, 0xff, 0x01, 0x00});
  const size_t fake_to = bytes.size();
  bytes.insert(bytes.end(), one.begin() + khep::log::kKlogHeaderLen, one.end());
  KlogReader r;
  std::string err;
  assert_true(r.OpenBytes(bytes, &err));
  assert_int_equal(r.records(), 2 * recs.size());
  const khep::log::KlogDamage& d = r.damage();
  assert_int_equal(d.skips.size(), 1);
  assert_int_equal(d.skips[0].offset_bytes, fake_from);
  assert_int_equal(d.skips[0].bytes, fake_to - fake_from);
}

// Two logs back to back: the second header is one stretch of 32 bytes, the
// records of both are read, and the report says so; a ReplayLink that
// stops at the first shutdown mark sees the same report.
void test_concatenated_logs_are_reported(void** state) {
  (void)state;
  std::vector<Record> recs = Session(10);
  std::string path = WriteLog(recs);
  std::vector<uint8_t> one = ReadAll(path);
  unlink(path.c_str());
  std::vector<uint8_t> two = one;
  two.insert(two.end(), one.begin(), one.end());
  KlogReader r;
  std::string err;
  assert_true(r.OpenBytes(two, &err));
  assert_int_equal(r.records(), 2 * recs.size());
  const khep::log::KlogDamage& d = r.damage();
  assert_int_equal(d.skips.size(), 1);
  assert_true(d.skips[0].why == khep::log::KlogSkipWhy::kSecondHeader);
  assert_int_equal(d.skips[0].offset_bytes, one.size());
  assert_int_equal(d.skips[0].bytes, khep::log::kKlogHeaderLen);
  assert_int_equal(d.records_lost, 0);
  const std::string text = khep::log::FormatDamage("khepd", "two.klog", d);
  assert_non_null(std::strstr(text.c_str(), "khepd: two.klog: damaged at byte "));
  assert_non_null(std::strstr(text.c_str(), "a second .klog header"));
  khep::log::ReplayLink replay(std::move(r));
  while (replay.Poll(0)) {
  }
  assert_string_equal(
      khep::log::FormatDamage("khepd", "two.klog", replay.reader().damage()).c_str(), text.c_str());
}

// Garbage between records: every stretch is counted, only the first
// kMaxListed are listed, so memory stays bounded.
void test_damage_list_is_bounded(void** state) {
  (void)state;
  std::vector<Record> recs = Session(200);
  std::string path = WriteLog(recs);
  std::vector<uint8_t> bytes = ReadAll(path);
  unlink(path.c_str());
  // Flip a data byte of every other record from the 5th on.
  size_t off = khep::log::kKlogHeaderLen;
  size_t flipped = 0;
  for (size_t i = 0; i < recs.size(); i++) {
    const size_t n = khep::log::EncodeRecord(recs[i]).size();
    if (i >= 4 && i % 2 == 0 && i + 3 < recs.size()) {
      bytes[off + 17] ^= 0x01;
      flipped++;
    }
    off += n;
  }
  KlogReader r;
  std::string err;
  assert_true(r.OpenBytes(bytes, &err));
  const khep::log::KlogDamage& d = r.damage();
  assert_true(flipped > khep::log::KlogDamage::kMaxListed);
  assert_int_equal(d.corrupt_records, flipped);
  assert_int_equal(d.records_lost, flipped);
  assert_int_equal(d.skips.size(), khep::log::KlogDamage::kMaxListed);
  assert_int_equal(d.unlisted, flipped - khep::log::KlogDamage::kMaxListed);
  assert_int_equal(r.records(), recs.size() - flipped);
  for (const khep::log::KlogSkip& k : d.skips) {
    assert_true(k.why == khep::log::KlogSkipWhy::kBadCrc);
    assert_true(k.records_exact && k.records == 1);
  }
}

void test_replay_stops_at_shutdown_mark(void** state) {
  (void)state;
  std::vector<Record> recs = Session(10);
  // A telemetry after the kBegin mark must not reach the pipeline.
  khep_telemetry late{};
  late.t_ms = 99999;
  recs.insert(recs.end() - 1, FrameRecord(RecordKind::kRxFrame, late, 200, 900000));
  std::string path = WriteLog(recs);
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  unlink(path.c_str());
  khep::log::ReplayLink replay(std::move(r));
  int ups = 0, telemetry = 0, other = 0;
  while (std::optional<khep::link::LinkEvent> e = replay.Poll(0)) {
    if (std::holds_alternative<khep::link::SessionUp>(*e)) {
      ups++;
    } else if (const auto* rx = std::get_if<khep::link::Received>(&*e)) {
      if (const auto* t = std::get_if<khep_telemetry>(&rx->message)) {
        assert_true(t->t_ms != 99999);
        telemetry++;
      } else {
        other++;
      }
    }
  }
  assert_true(replay.AtEnd());
  assert_int_equal(ups, 1);
  assert_int_equal(telemetry, 10);
  assert_int_equal(other, 2);  // HELLO, INFO
  assert_int_equal(replay.stats().rx_bad_crc, 2);
  assert_true(replay.Send(khep::link::Message(khep_set_speed{1, 1})));
  assert_int_equal(replay.sent(), 1);
}

void test_summary_counts_and_rate(void** state) {
  (void)state;
  std::string path = WriteLog(Session(251));
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  khep::log::LogSummary s = khep::log::Summarise(r);
  unlink(path.c_str());
  assert_int_equal(s.telemetry, 251);
  assert_int_equal(s.by_message["TELEMETRY"].rx, 251);
  assert_int_equal(s.by_message["SET_SPEED"].tx, 50);
  assert_int_equal(s.by_message["HELLO"].rx, 1);
  assert_int_equal(s.telemetry_span_ms, 5000);
  assert_true(std::fabs(s.telemetry_hz() - 50.0) < 1e-9);
  assert_int_equal(s.telemetry_missing, 0);
  assert_int_equal(s.sessions, 1);
  assert_true(s.has_stats);
  assert_int_equal(s.stats.rx_bad_crc, 2);
  assert_true(s.shutdown_confirmed);
  std::string text = khep::log::FormatSummary(s);
  assert_true(text.find("telemetry_rate_hz: 50.00") != std::string::npos);
  assert_true(text.find("crc: 2") != std::string::npos);
}

void test_missing_telemetry_counted_on_robot_time(void** state) {
  (void)state;
  std::vector<Record> recs = Session(20);
  // Drop telemetry 8, 9 and 10: a 80 ms interval is three missing frames.
  std::vector<Record> cut;
  int tel = 0;
  for (const Record& r : recs) {
    std::optional<khep_frame> f = khep::link::FrameOf(r);
    bool is_tel = r.kind == RecordKind::kRxFrame && f && f->id == KHEP_MSG_TELEMETRY;
    if (is_tel && (tel++ >= 8 && tel <= 11)) continue;
    cut.push_back(r);
  }
  std::string path = WriteLog(cut);
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  khep::log::LogSummary s = khep::log::Summarise(r);
  unlink(path.c_str());
  assert_int_equal(s.telemetry, 17);
  assert_int_equal(s.telemetry_missing, 3);
}

void test_export_csv_and_tum(void** state) {
  (void)state;
  std::string path = WriteLog(Session(4));
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  unlink(path.c_str());
  std::ostringstream csv;
  assert_int_equal(khep::log::ExportTelemetryCsv(r, csv), 4);
  std::string c = csv.str();
  assert_true(c.rfind("t_ms,left_pulses,right_pulses,ir0,", 0) == 0);
  assert_true(c.find("\n5060,9,9,0,0,0,0,0,0,0,0,720,0,0,0,0\n") != std::string::npos);
  std::ostringstream tum;
  assert_int_equal(khep::log::ExportFirmwareTum(r, tum), 4);
  assert_true(tum.str().rfind("5.000 0.000000 0.000000 0 0 0 0.000000000 1.000000000\n", 0) == 0);
  std::ostringstream one;
  khep::log::WriteTumLine(one, 1234567, -1500000, 250, 16384);  // 90 degrees
  assert_string_equal(one.str().c_str(),
                      "1234.567 -1.500000 0.000250 0 0 0 0.707106781 0.707106781\n");
}

void test_key_record_roundtrip(void** state) {
  (void)state;
  std::vector<Record> recs = Session(10);
  const size_t at = 8;  // among the TELEMETRY records
  recs.insert(recs.begin() + static_cast<std::ptrdiff_t>(at),
              khep::log::MakeKeyRecord(khep::log::kFoodKey, 123456));
  std::string path = WriteLog(recs);
  KlogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  size_t i = 0;
  size_t keys = 0;
  while (std::optional<Record> got = r.Next()) {
    assert_true(i < recs.size());
    assert_true(Same(*got, recs[i]));
    if (std::optional<uint8_t> k = khep::log::KeyOf(*got)) {
      assert_int_equal(i, at);
      assert_int_equal(*k, ' ');
      assert_int_equal(got->host_us, 123456);
      assert_false(got->has_robot_t);
      // What a reader that does not know input records sees: an event of
      // no known type, which it skips.
      assert_false(khep::link::EventTypeOf(*got).has_value());
      keys++;
    }
    i++;
  }
  assert_int_equal(i, recs.size());
  assert_int_equal(keys, 1);
  assert_int_equal(r.damage().torn_tail_bytes + r.damage().corrupt_records, 0);
  // Other records are not key records.
  assert_false(khep::log::KeyOf(recs[0]).has_value());
  assert_false(
      khep::log::KeyOf(khep::link::MakeTextEvent(khep::link::EventType::kNote, "x")).has_value());

  // log info counts it; the link events around it are unchanged.
  r.Rewind();
  khep::log::LogSummary s = khep::log::Summarise(r);
  assert_int_equal(s.key_presses, 1);
  assert_int_equal(s.telemetry, 10);
  assert_true(khep::log::FormatSummary(s).find("key_presses: 1\n") != std::string::npos);
  unlink(path.c_str());
}

// CRC-32 bit by bit, independent of the reader's table.
uint32_t SlowCrc32(const std::vector<uint8_t>& b, size_t from, size_t to) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = from; i < to; i++) {
    c ^= b[i];
    for (int k = 0; k < 8; k++) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
  }
  return ~c;
}

void PutLe(std::vector<uint8_t>* b, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; i++) b->push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void test_v1_log_without_inputs_reads(void** state) {
  (void)state;
  // Version 1 as klog.hpp documents it, byte by byte: the logs written
  // before key records existed.
  std::vector<uint8_t> b = {'K', 'L', 'O', 'G', '\r', '\n', 0x1a, '\n'};
  PutLe(&b, 1, 2);   // format version
  PutLe(&b, 32, 2);  // header length
  PutLe(&b, KHEP_PROTO_VERSION, 2);
  PutLe(&b, 0, 2);
  PutLe(&b, KHEP_SCHEMA_HASH, 4);
  PutLe(&b, 1700000000000000ull, 8);
  PutLe(&b, SlowCrc32(b, 0, 28), 4);
  std::vector<Record> recs = Session(20);
  for (const Record& r : recs) {
    const size_t start = b.size();
    PutLe(&b, 14 + r.data.size(), 2);
    b.push_back(static_cast<uint8_t>(r.kind));
    b.push_back(r.has_robot_t ? 1 : 0);
    PutLe(&b, r.host_us, 8);
    PutLe(&b, r.robot_t_ms, 4);
    b.insert(b.end(), r.data.begin(), r.data.end());
    PutLe(&b, SlowCrc32(b, start, b.size()), 4);
  }
  // The writer of this build still writes exactly these bytes (but the
  // header's start time).
  std::string path = WriteLog(recs);
  std::vector<uint8_t> written = ReadAll(path);
  unlink(path.c_str());
  assert_int_equal(written.size(), b.size());
  assert_true(std::equal(written.begin() + 32, written.end(), b.begin() + 32));

  KlogReader r;
  std::string err;
  assert_true(r.OpenBytes(b, &err));
  assert_int_equal(r.header().format_version, 1);
  size_t n = 0;
  while (std::optional<Record> got = r.Next()) {
    assert_true(Same(*got, recs[n]));
    assert_false(khep::log::KeyOf(*got).has_value());
    n++;
  }
  assert_int_equal(n, recs.size());
  r.Rewind();
  khep::log::LogSummary s = khep::log::Summarise(r);
  assert_int_equal(s.key_presses, 0);
  assert_int_equal(s.telemetry, 20);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_records_roundtrip),
      cmocka_unit_test(test_bad_header_is_refused),
      cmocka_unit_test(test_torn_tail_at_every_offset),
      cmocka_unit_test(test_concatenated_logs_are_reported),
      cmocka_unit_test(test_damage_list_is_bounded),
      cmocka_unit_test(test_corrupt_record_mid_file_is_skipped),
      cmocka_unit_test(test_range_crc_is_crc32),
      cmocka_unit_test(test_fake_record_headers_resync),
      cmocka_unit_test(test_replay_stops_at_shutdown_mark),
      cmocka_unit_test(test_summary_counts_and_rate),
      cmocka_unit_test(test_missing_telemetry_counted_on_robot_time),
      cmocka_unit_test(test_export_csv_and_tum),
      cmocka_unit_test(test_key_record_roundtrip),
      cmocka_unit_test(test_v1_log_without_inputs_reads),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
