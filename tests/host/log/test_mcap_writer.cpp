// The MCAP writer (khep/log/mcap_writer.hpp): the CRC-32 check value, the
// layout of a small file read back field by field, byte for byte against
// the reviewed fixture fixtures/mcap/two_messages.mcap (which
// tests/integration/mcap_check.py, a reader written apart from the writer,
// checks too: ctest mcap_check_fixture), misuse refused, and a failing
// sink failing the writer for good with nothing written after it.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "khep/log/mcap_writer.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::log::McapWriter;

const char kFixture[] = "fixtures/mcap/two_messages.mcap";

uint64_t U64(const std::vector<uint8_t>& b, size_t at) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; i--) v = (v << 8) | b[at + i];
  return v;
}

uint32_t U32(const std::vector<uint8_t>& b, size_t at) {
  return static_cast<uint32_t>(b[at]) | static_cast<uint32_t>(b[at + 1]) << 8 |
         static_cast<uint32_t>(b[at + 2]) << 16 | static_cast<uint32_t>(b[at + 3]) << 24;
}

// The fixture's content: two schemas, two channels, two messages.
std::vector<uint8_t> TwoMessages() {
  std::vector<uint8_t> out;
  McapWriter w([&out](const uint8_t* d, size_t n) {
    out.insert(out.end(), d, d + n);
    return true;
  });
  assert_true(w.Open("", "khep test"));
  const uint16_t pose = w.AddSchema("foxglove.PoseInFrame", "jsonschema",
                                    "{\"title\":\"foxglove.PoseInFrame\",\"type\":\"object\"}");
  const uint16_t log =
      w.AddSchema("foxglove.Log", "jsonschema", "{\"title\":\"foxglove.Log\",\"type\":\"object\"}");
  assert_int_equal(pose, 1);
  assert_int_equal(log, 2);
  const uint16_t est = w.AddChannel(pose, "/estimate", "json", {{"frame", "map"}});
  const uint16_t ev = w.AddChannel(log, "/events", "json");
  assert_int_equal(est, 1);
  assert_int_equal(ev, 2);
  assert_true(w.Write(est, 1500000000,
                      "{\"timestamp\":{\"sec\":1,\"nsec\":500000000},\"frame_id\":\"map\","
                      "\"pose\":{\"position\":{\"x\":0.1,\"y\":0.2,\"z\":0},"
                      "\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}}"));
  assert_true(w.Write(ev, 2000000000,
                      "{\"timestamp\":{\"sec\":2,\"nsec\":0},\"level\":2,\"message\":\"hello\","
                      "\"name\":\"khepd\",\"file\":\"\",\"line\":0}"));
  assert_int_equal(w.messages(), 2);
  assert_true(w.Close());
  assert_int_equal(w.bytes(), out.size());
  return out;
}

void test_crc32_check_value(void** state) {
  (void)state;
  const char* s = "123456789";
  assert_int_equal(khep::log::Crc32(0, reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
  // In two parts, the same.
  const uint32_t a = khep::log::Crc32(0, reinterpret_cast<const uint8_t*>(s), 4);
  assert_int_equal(khep::log::Crc32(a, reinterpret_cast<const uint8_t*>(s) + 4, 5), 0xCBF43926u);
}

void test_layout_read_back(void** state) {
  (void)state;
  const std::vector<uint8_t> b = TwoMessages();
  const uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  assert_memory_equal(b.data(), magic, 8);
  assert_memory_equal(b.data() + b.size() - 8, magic, 8);
  // Header: opcode 1, profile "" and library "khep test".
  assert_int_equal(b[8], 0x01);
  assert_int_equal(U64(b, 9), 4 + 0 + 4 + 9);
  // Walk the records: opcodes in order, lengths within the file.
  std::vector<int> ops;
  size_t pos = 8, data_end = 0, footer = 0;
  while (pos < b.size() - 8) {
    ops.push_back(b[pos]);
    if (b[pos] == 0x0F) data_end = pos;
    if (b[pos] == 0x02) footer = pos;
    const uint64_t len = U64(b, pos + 1);
    assert_true(pos + 9 + len <= b.size() - 8);
    pos += 9 + len;
  }
  assert_int_equal(pos, b.size() - 8);
  const std::vector<int> want = {0x01, 0x03, 0x03, 0x04, 0x04, 0x05, 0x05, 0x0F,  // data
                                 0x03, 0x03, 0x04, 0x04, 0x0B,                    // summary
                                 0x0E, 0x0E, 0x0E,                                // offsets
                                 0x02};
  assert_true(ops == want);
  // DataEnd: the CRC of every byte before it.
  assert_int_equal(U32(b, data_end + 9), khep::log::Crc32(0, b.data(), data_end));
  // Footer: summary_start right after DataEnd, the CRC from there through
  // summary_offset_start.
  const uint64_t summary_start = U64(b, footer + 9);
  assert_int_equal(summary_start, data_end + 9 + 4);
  assert_int_equal(b[U64(b, footer + 17)], 0x0E);
  assert_int_equal(U32(b, footer + 25),
                   khep::log::Crc32(0, b.data() + summary_start, footer + 25 - summary_start));
}

void test_matches_fixture(void** state) {
  (void)state;
  const std::vector<uint8_t> b = TwoMessages();
  std::ifstream in(kFixture, std::ios::binary);
  if (getenv("KHEP_WRITE_FIXTURE")) {
    // Regenerate: KHEP_WRITE_FIXTURE=1 from tests/, then review with xxd.
    std::ofstream(kFixture, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    return;
  }
  assert_true(in.good());
  const std::vector<uint8_t> want((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  assert_int_equal(b.size(), want.size());
  assert_memory_equal(b.data(), want.data(), b.size());
}

void test_misuse_refused(void** state) {
  (void)state;
  std::vector<uint8_t> out;
  McapWriter w([&out](const uint8_t* d, size_t n) {
    out.insert(out.end(), d, d + n);
    return true;
  });
  assert_int_equal(w.AddSchema("a", "jsonschema", "{}"), 0);  // before Open
  assert_true(w.Open("", "t"));
  assert_false(w.Open("", "t"));                       // twice
  assert_int_equal(w.AddChannel(3, "/x", "json"), 0);  // no schema 3
  assert_false(w.Write(1, 0, "{}"));                   // no channel 1
  const uint16_t c = w.AddChannel(0, "/x", "json");    // schema 0: none
  assert_int_equal(c, 1);
  assert_true(w.Write(c, 0, "{}"));
  assert_true(w.Close());
  const size_t closed = out.size();
  assert_false(w.Write(c, 1, "{}"));  // after Close
  assert_false(w.Close());
  assert_int_equal(out.size(), closed);
}

void test_failed_sink_fails_for_good(void** state) {
  (void)state;
  std::vector<uint8_t> out;
  size_t budget = 200;  // bytes the sink takes before it fails (one message fits)
  int calls_after = 0;
  McapWriter w([&](const uint8_t* d, size_t n) {
    if (n > budget) {
      calls_after++;
      return false;
    }
    budget -= n;
    out.insert(out.end(), d, d + n);
    return true;
  });
  assert_true(w.Open("", "t"));
  const uint16_t s = w.AddSchema("foxglove.Log", "jsonschema", "{}");
  const uint16_t c = w.AddChannel(s, "/events", "json");
  assert_true(s != 0 && c != 0);
  bool ok = true;
  for (int i = 0; i < 10 && ok; i++) ok = w.Write(c, i, std::string(40, 'x'));
  assert_false(ok);
  assert_true(w.failed());
  const size_t at_failure = out.size();
  assert_false(w.Write(c, 99, "{}"));
  assert_int_equal(w.AddChannel(s, "/more", "json"), 0);
  assert_false(w.Close());
  assert_int_equal(out.size(), at_failure);  // nothing after the failure
  assert_int_equal(calls_after, 1);          // and the sink was not asked again
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_crc32_check_value),
      cmocka_unit_test(test_layout_read_back),
      cmocka_unit_test(test_matches_fixture),
      cmocka_unit_test(test_misuse_refused),
      cmocka_unit_test(test_failed_sink_fails_for_good),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
