// khep::srec: records from lines and from character streams, the writer,
// the image model and the file validator with its line numbers.
//
// Reference records were computed independently (by hand-written Python,
// and the S1 record is the well-known Wikipedia example); the rest of the
// fixtures are literal text so that every expected line number can be
// read off the test.
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "khep/srec.hpp"

#include "cmocka_cpp.hpp"

using khep::srec::Error;
using khep::srec::FileReport;
using khep::srec::Image;
using khep::srec::ParseLine;
using khep::srec::ParseResult;
using khep::srec::StreamParser;
using khep::srec::Validate;

namespace {

// A good 7-line file: S0 "test", 64 bytes at 0x108000 (byte i = i), S5, S7.
const char* const kGood[] = {
    "S00700007465737438",
    "S31500108000000102030405060708090A0B0C0D0E0FE2",
    "S31500108010101112131415161718191A1B1C1D1E1FD2",
    "S31500108020202122232425262728292A2B2C2D2E2FC2",
    "S31500108030303132333435363738393A3B3C3D3E3FB2",
    "S5030004F8",
    "S705001080006A",
};
constexpr size_t kGoodLines = sizeof kGood / sizeof kGood[0];

std::vector<std::string> GoodLines() { return std::vector<std::string>(kGood, kGood + kGoodLines); }

std::string Join(const std::vector<std::string>& lines, const char* eol = "\n") {
  std::string s;
  for (const std::string& l : lines) s += l + eol;
  return s;
}

// The first error, or a failure if there is none.
const khep::srec::Issue& FirstError(const FileReport& r) {
  if (r.errors.empty()) fail_msg("expected an error, the file validated");
  return r.errors.front();
}

void ExpectFirstError(const std::string& text, size_t line, Error e) {
  FileReport r = Validate(text);
  const khep::srec::Issue& i = FirstError(r);
  if (i.line != line || i.error != e) {
    fail_msg("expected line %zu '%s', got '%s'", line, khep::srec::ErrorName(e),
             khep::srec::ToString(i).c_str());
  }
}

void test_parse_reference_records(void** state) {
  (void)state;
  ParseResult r = ParseLine("S1130000285F245F2212226A000424290008237C2A");
  assert_true(r.ok());
  assert_int_equal(r.record.type, 1);
  assert_int_equal(r.record.address, 0);
  assert_int_equal(r.record.data.size(), 16);
  assert_int_equal(r.record.data[0], 0x28);
  assert_int_equal(r.record.data[15], 0x7C);
  assert_int_equal(r.record.checksum, 0x2A);

  r = ParseLine("S31500108010101112131415161718191A1B1C1D1E1FD2\r\n");
  assert_true(r.ok());
  assert_int_equal(r.record.type, 3);
  assert_int_equal(r.record.address, 0x108010);
  assert_int_equal(r.record.data[0], 0x10);

  r = ParseLine("S20710804001020322");
  assert_true(r.ok());
  assert_int_equal(r.record.address, 0x108040);
  assert_int_equal(r.record.data.size(), 3);

  r = ParseLine("S9030000FC");
  assert_true(r.ok());
  assert_true(r.record.is_end());
  assert_true(r.record.data.empty());
  r = ParseLine("S8041080006B");
  assert_true(r.ok());
  assert_int_equal(r.record.address, 0x108000);
  r = ParseLine("S5030004F8");
  assert_true(r.ok());
  assert_true(r.record.is_count());
  assert_int_equal(r.record.address, 4);
  r = ParseLine("S00700007465737438");
  assert_true(r.ok());
  assert_true(r.record.is_header());
  assert_memory_equal(r.record.data.data(), "test", 4);
}

void test_parse_lower_case_hex(void** state) {
  (void)state;
  ParseResult r = ParseLine("S1130000285f245f2212226a000424290008237c2a");
  assert_true(r.ok());
  assert_int_equal(r.record.data[1], 0x5F);
  // Only an upper-case 'S' starts a record.
  r = ParseLine("s1130000285F245F2212226A000424290008237C2A");
  assert_int_equal(r.error, Error::kNoStart);
}

void test_parse_errors(void** state) {
  (void)state;
  ParseResult r = ParseLine("S1130000285F245F2212226A000424290008237C2B");
  assert_int_equal(r.error, Error::kBadChecksum);
  assert_true(r.detail.find("0x2B") != std::string::npos);
  assert_true(r.detail.find("0x2A") != std::string::npos);

  r = ParseLine("S1130000285F245G2212226A000424290008237C2A");
  assert_int_equal(r.error, Error::kBadHex);
  assert_int_equal(r.column, 16);

  r = ParseLine("S1130000285F245F2212226A000424290008237C2");  // one digit short
  assert_int_equal(r.error, Error::kOddLength);

  r = ParseLine("S1130000285F245F2212226A000424290008232A");  // a byte missing
  assert_int_equal(r.error, Error::kLengthMismatch);

  r = ParseLine("S1130000285F245F2212226A000424290008237C2A00");  // one too many
  assert_int_equal(r.error, Error::kLengthMismatch);

  r = ParseLine("S4030000FC");
  assert_int_equal(r.error, Error::kBadType);
  r = ParseLine("SX030000FC");
  assert_int_equal(r.error, Error::kBadType);
  r = ParseLine("S");
  assert_int_equal(r.error, Error::kBadType);

  r = ParseLine(":10010000214601360121470136007EFE09D2190140");  // Intel hex
  assert_int_equal(r.error, Error::kNoStart);
  r = ParseLine("   ");
  assert_int_equal(r.error, Error::kNoStart);

  r = ParseLine("S1020000");  // count 2 < 2 address bytes + checksum
  assert_int_equal(r.error, Error::kCountTooSmall);
  r = ParseLine("S1");
  assert_int_equal(r.error, Error::kLengthMismatch);
}

void test_checksum_and_address_bytes(void** state) {
  (void)state;
  const uint8_t d[] = {0x28, 0x5F, 0x24, 0x5F, 0x22, 0x12, 0x22, 0x6A,
                       0x00, 0x04, 0x24, 0x29, 0x00, 0x08, 0x23, 0x7C};
  assert_int_equal(khep::srec::Checksum(0, 2, d, sizeof d), 0x2A);
  assert_int_equal(khep::srec::Checksum(0x108000, 4, nullptr, 0), 0x6A);
  const int expect[10] = {2, 2, 3, 4, -1, 2, 3, 4, 3, 2};
  for (int t = 0; t < 10; t++) assert_int_equal(khep::srec::AddressBytes(t), expect[t]);
  assert_int_equal(khep::srec::AddressBytes(10), -1);
  assert_int_equal(khep::srec::EndTypeFor(3), 7);
  assert_int_equal(khep::srec::EndTypeFor(1), 9);
  assert_int_equal(khep::srec::DataTypeFor(8), 2);
  assert_int_equal(khep::srec::EndTypeFor(5), 0);
}

void test_format_record(void** state) {
  (void)state;
  const uint8_t d[] = {0x28, 0x5F, 0x24, 0x5F, 0x22, 0x12, 0x22, 0x6A,
                       0x00, 0x04, 0x24, 0x29, 0x00, 0x08, 0x23, 0x7C};
  assert_string_equal(khep::srec::FormatRecord(1, 0, d, sizeof d).c_str(),
                      "S1130000285F245F2212226A000424290008237C2A");
  assert_string_equal(khep::srec::FormatRecord(7, 0x108000, nullptr, 0).c_str(), "S705001080006A");
  assert_string_equal(khep::srec::FormatRecord(5, 4, nullptr, 0).c_str(), "S5030004F8");
  // Refusals: reserved type, address too wide, too much data, null data.
  assert_true(khep::srec::FormatRecord(4, 0, nullptr, 0).empty());
  assert_true(khep::srec::FormatRecord(1, 0x10000, d, 1).empty());
  assert_true(khep::srec::FormatRecord(2, 0x1000000, d, 1).empty());
  std::vector<uint8_t> big(251);
  assert_false(khep::srec::FormatRecord(3, 0, big.data(), 250).empty());
  assert_true(khep::srec::FormatRecord(3, 0, big.data(), 251).empty());
  assert_true(khep::srec::FormatRecord(3, 0, nullptr, 1).empty());
}

// Feeds text; collects records and errors in order.
struct StreamLog {
  std::vector<khep::srec::Record> records;
  std::vector<Error> errors;
  std::vector<std::string> details;
};
StreamLog FeedAll(StreamParser& p, const std::string& text) {
  StreamLog log;
  for (char c : text) {
    StreamParser::Result r = p.Feed(c);
    if (r == StreamParser::Result::kRecord) log.records.push_back(p.record());
    if (r == StreamParser::Result::kError) {
      log.errors.push_back(p.error());
      log.details.push_back(p.detail());
    }
  }
  return log;
}

void test_stream_parser_records_without_line_ends(void** state) {
  (void)state;
  StreamParser p;
  // Junk before, no separator between two records (MicroPsi sends none),
  // CR LF after others, lower case in one.
  const std::string text = std::string("ROM junk\r\n") + kGood[0] + kGood[1] + "\r\n" +
                           "s3 noise " + "S31500108010101112131415161718191a1b1c1d1e1fd2" + "\n" +
                           kGood[6];
  StreamLog log = FeedAll(p, text);
  assert_int_equal(log.errors.size(), 0);
  assert_int_equal(log.records.size(), 4);
  assert_int_equal(log.records[0].type, 0);
  assert_int_equal(log.records[1].address, 0x108000);
  assert_int_equal(log.records[2].address, 0x108010);
  assert_int_equal(log.records[2].data[10], 0x1A);
  assert_true(log.records[3].is_end());
  assert_int_equal(log.records[3].address, 0x108000);
  assert_false(p.in_record());
  // "ROM junk\r\n" (10) + "\r\n" (2) + "s3 noise " (9) + "\n" (1)
  assert_int_equal(p.skipped(), 22);
}

void test_stream_parser_errors_and_recovery(void** state) {
  (void)state;
  StreamParser p;
  // Bad checksum, then a good record.
  StreamLog log =
      FeedAll(p, std::string("S1130000285F245F2212226A000424290008237C2B\n") + kGood[1]);
  assert_int_equal(log.errors.size(), 1);
  assert_int_equal(log.errors[0], Error::kBadChecksum);
  assert_int_equal(log.records.size(), 1);

  // A line end inside a record: cut short.
  p.Reset();
  log = FeedAll(p, std::string("S3150010800000010203\n") + kGood[6]);
  assert_int_equal(log.errors.size(), 1);
  assert_int_equal(log.errors[0], Error::kLengthMismatch);
  assert_true(log.details[0].find("after 8 of 21 bytes") != std::string::npos);
  assert_int_equal(log.records.size(), 1);

  // Bad hex, bad type, S4, count too small, each followed by a good record.
  p.Reset();
  log = FeedAll(p, std::string("S31500108000Z") + kGood[6] + "SQ" + kGood[6] + "S4" + kGood[6] +
                       "S102FFFF" + kGood[6] + "S100" + kGood[6]);
  assert_int_equal(log.errors.size(), 5);
  assert_int_equal(log.errors[0], Error::kBadHex);
  assert_int_equal(log.errors[1], Error::kBadType);
  assert_int_equal(log.errors[2], Error::kBadType);
  assert_int_equal(log.errors[3], Error::kCountTooSmall);
  assert_int_equal(log.errors[4], Error::kCountTooSmall);
  assert_int_equal(log.records.size(), 5);

  // Half a record: no result yet.
  p.Reset();
  log = FeedAll(p, "S3150010800000");
  assert_int_equal(log.records.size() + log.errors.size(), 0);
  assert_true(p.in_record());
}

void test_image_add_merge_overlap(void** state) {
  (void)state;
  Image img;
  const uint8_t a[4] = {1, 2, 3, 4};
  assert_true(img.Add(0x1000, a, 4));
  assert_true(img.Add(0x1008, a, 4));
  assert_int_equal(img.segments().size(), 2);
  assert_true(img.Add(0x1004, a, 4));  // bridges the gap: one segment
  assert_int_equal(img.segments().size(), 1);
  assert_int_equal(img.size_bytes(), 12);
  assert_true(img.Add(0x0FFC, a, 4));  // prepends
  assert_int_equal(img.segments().size(), 1);
  assert_int_equal(img.low(), 0x0FFC);
  assert_int_equal(img.high_end(), 0x100C);
  assert_false(img.Add(0x100B, a, 1));                            // last byte taken
  assert_false(img.Add(0x0FF0, std::vector<uint8_t>(13, 0)));     // runs into the start
  assert_false(img.Add(0x0F00, std::vector<uint8_t>(0x200, 0)));  // covers all
  assert_int_equal(img.size_bytes(), 16);
  assert_int_equal(*img.ByteAt(0x1005), 2);
  assert_false(img.ByteAt(0x100C).has_value());
  assert_false(img.ByteAt(0x0FFB).has_value());
  assert_false(img.Add(0xFFFFFFFEu, a, 4));  // past 2^32
  assert_true(img.Add(0xFFFFFFFCu, a, 4));   // ends exactly at 2^32
  assert_int_equal(img.high_end(), uint64_t{1} << 32);
}

void test_validate_good_file(void** state) {
  (void)state;
  FileReport r = Validate(Join(GoodLines()));
  assert_true(r.ok());
  assert_int_equal(r.warnings.size(), 0);
  assert_int_equal(r.lines, 7);
  assert_int_equal(r.records.size(), 7);
  assert_int_equal(r.data_records, 4);
  assert_int_equal(r.image.size_bytes(), 64);
  assert_int_equal(r.image.low(), 0x108000);
  assert_int_equal(*r.image.entry, 0x108000);
  assert_string_equal(r.image.header.c_str(), "test");
  for (uint32_t i = 0; i < 64; i++) assert_int_equal(*r.image.ByteAt(0x108000 + i), i);
  size_t chars = 0;
  for (size_t i = 0; i < kGoodLines; i++) chars += std::string(kGood[i]).size() + 1;
  assert_int_equal(r.download_bytes, chars);
  assert_int_equal(r.records[3].line, 4);
  assert_string_equal(r.records[3].text.c_str(), kGood[3]);
  // CR LF, blank lines and no final line end change nothing but numbers.
  std::string crlf = Join(GoodLines(), "\r\n");
  crlf.pop_back();
  crlf.pop_back();
  FileReport r2 = Validate("\r\n" + crlf);
  assert_true(r2.ok());
  assert_int_equal(r2.lines, 8);
  assert_int_equal(r2.records[0].line, 2);
  assert_int_equal(r2.download_bytes, chars);
}

void test_validate_bad_checksum_line(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l[3].back() = '3';  // C2 -> C3
  ExpectFirstError(Join(l), 4, Error::kBadChecksum);
  FileReport r = Validate(Join(l));
  assert_int_equal(r.errors.size(), 1);
  assert_true(khep::srec::ToString(r.errors[0]).rfind("line 4: bad checksum", 0) == 0);
}

void test_validate_bad_hex_and_odd_length(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l[2][10] = 'g';
  ExpectFirstError(Join(l), 3, Error::kBadHex);
  l = GoodLines();
  l[4].pop_back();
  ExpectFirstError(Join(l), 5, Error::kOddLength);
  // With a blank line before it, the number is the file's line number.
  ExpectFirstError("\n\n" + Join(l), 7, Error::kOddLength);
  l = GoodLines();
  l[1] = "S315" + l[1].substr(4, l[1].size() - 6);  // one data byte short
  ExpectFirstError(Join(l), 2, Error::kLengthMismatch);
}

void test_validate_address_range(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  // Just below user RAM.
  l.insert(l.begin() + 2, "S30600107FFF016A");
  ExpectFirstError(Join(l), 3, Error::kAddressRange);
  FileReport r = Validate(Join(l));
  assert_true(r.errors[0].message.find("0x107FFF") != std::string::npos);
  // Ending exactly at 0x13FFFF is fine, one byte further is not.
  l = GoodLines();
  l.insert(l.begin() + 5, "S3090013FFFC01020304DE");
  l[5 + 1] = "S5030005F7";
  FileReport ok = Validate(Join(l));
  assert_true(ok.ok());
  assert_int_equal(ok.image.segments().size(), 2);
  l[5] = "S3090013FFFD01020304DD";
  ExpectFirstError(Join(l), 6, Error::kAddressRange);
  // 16-bit S1 data is always outside (the loader's offset trick is not ours).
  l = GoodLines();
  l.insert(l.begin() + 1, "S1130000285F245F2212226A000424290008237C2A");
  ExpectFirstError(Join(l), 2, Error::kAddressRange);
  // A custom range accepts it.
  khep::srec::ValidateOptions o;
  o.range = {0, 0x140000};
  l = GoodLines();
  l[5] = "S1130000285F245F2212226A000424290008237C2A";  // replaces the S5
  assert_true(Validate(Join(l), o).ok());
  assert_false(Validate(Join(l), o).warnings.empty());  // mixed S1/S3
}

void test_validate_entry_range(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l[6] = "S70500200000DA";  // entry 0x200000
  ExpectFirstError(Join(l), 7, Error::kEntryRange);
}

void test_validate_missing_end(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l.pop_back();
  FileReport r = Validate(Join(l));
  const khep::srec::Issue& i = FirstError(r);
  assert_int_equal(i.line, 0);
  assert_int_equal(i.error, Error::kMissingEnd);
  assert_true(khep::srec::ToString(i).rfind("file: missing end record", 0) == 0);
}

void test_validate_duplicate_end_and_data_after_end(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l.push_back("");
  l.push_back(kGood[6]);
  ExpectFirstError(Join(l), 9, Error::kDuplicateEnd);
  FileReport r = Validate(Join(l));
  assert_true(r.errors[0].message.find("line 7") != std::string::npos);
  l = GoodLines();
  l.push_back("S9030000FC");
  ExpectFirstError(Join(l), 8, Error::kDuplicateEnd);
  l = GoodLines();
  l.push_back("S20710804001020322");  // a valid S2 record
  ExpectFirstError(Join(l), 8, Error::kDataAfterEnd);
}

void test_validate_overlap_count_and_size(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l.insert(l.begin() + 3, "S30900108008090909093A");  // inside record 2
  ExpectFirstError(Join(l), 4, Error::kOverlap);
  l = GoodLines();
  l[5] = "S5030005F7";
  ExpectFirstError(Join(l), 6, Error::kCountMismatch);
  khep::srec::ValidateOptions o;
  o.max_bytes = 63;
  FileReport r = Validate(Join(GoodLines()), o);
  assert_int_equal(FirstError(r).error, Error::kTooLarge);
  assert_int_equal(FirstError(r).line, 0);
  o.max_bytes = 64;
  assert_true(Validate(Join(GoodLines()), o).ok());
  r = Validate("S00700007465737438\nS705001080006A\n");
  assert_int_equal(FirstError(r).error, Error::kNoData);
  r = Validate("");
  assert_false(r.ok());
}

void test_validate_collects_errors_in_order(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l[1].back() = '0';
  l[3][5] = 'x';
  l.pop_back();
  FileReport r = Validate(Join(l));
  // Checksum, hex, missing end; the S5 still counts the two bad data
  // records, so it does not add a follow-on error.
  assert_int_equal(r.errors.size(), 3);
  assert_int_equal(r.errors[0].line, 2);
  assert_int_equal(r.errors[0].error, Error::kBadChecksum);
  assert_int_equal(r.errors[1].line, 4);
  assert_int_equal(r.errors[1].error, Error::kBadHex);
  assert_int_equal(r.errors[2].error, Error::kMissingEnd);
  khep::srec::ValidateOptions o;
  o.max_errors = 1;
  r = Validate(Join(l), o);
  assert_int_equal(r.errors.size(), 1);
  assert_true(r.errors_truncated);
}

void test_validate_warnings(void** state) {
  (void)state;
  std::vector<std::string> l = GoodLines();
  l.erase(l.begin());
  FileReport r = Validate(Join(l));
  assert_true(r.ok());
  assert_int_equal(r.warnings.size(), 1);  // no S0
  l = GoodLines();
  l[6] = "S8041080006B";  // S8 end after S3 data
  r = Validate(Join(l));
  assert_true(r.ok());
  assert_int_equal(r.warnings.size(), 1);
  assert_int_equal(r.warnings[0].line, 7);
}

void test_write_image_round_trip(void** state) {
  (void)state;
  Image img;
  std::vector<uint8_t> a(100), b(7);
  for (size_t i = 0; i < a.size(); i++) a[i] = static_cast<uint8_t>(i * 7);
  for (size_t i = 0; i < b.size(); i++) b[i] = static_cast<uint8_t>(0xF0 + i);
  assert_true(img.Add(0x108000, a));
  assert_true(img.Add(0x120000, b));
  img.entry = 0x108000;
  img.header = "unit";
  khep::srec::WriteOptions wo;
  wo.bytes_per_record = 32;
  wo.count_record = true;
  std::vector<std::string> lines = khep::srec::WriteImage(img, wo);
  // S0, 4 + 1 data, S5, S7
  assert_int_equal(lines.size(), 8);
  assert_string_equal(lines.back().c_str(), "S705001080006A");
  FileReport r = Validate(Join(lines));
  assert_true(r.ok());
  assert_int_equal(r.warnings.size(), 0);
  assert_int_equal(r.image.segments().size(), 2);
  assert_true(r.image.segments()[0].bytes == a);
  assert_true(r.image.segments()[1].bytes == b);
  assert_string_equal(r.image.header.c_str(), "unit");
  wo.data_type = 1;  // 0x108000 does not fit 16 bits
  assert_true(khep::srec::WriteImage(img, wo).empty());
  wo.data_type = 3;
  wo.bytes_per_record = 252;
  assert_true(khep::srec::WriteImage(img, wo).empty());
}

void test_validate_file_io(void** state) {
  (void)state;
  FileReport r = khep::srec::ValidateFile("/nonexistent/khep.s37");
  assert_int_equal(FirstError(r).error, Error::kIo);
  char path[] = "/tmp/khep_srec_XXXXXX";
  int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  std::string text = Join(GoodLines(), "\r\n");
  fwrite(text.data(), 1, text.size(), f);
  fclose(f);
  r = khep::srec::ValidateFile(path);
  remove(path);
  assert_true(r.ok());
  assert_int_equal(r.data_records, 4);
}

void test_download_seconds(void** state) {
  (void)state;
  // 38400 characters at 38400 baud, 11 bits each: 11 s.
  assert_true(khep::srec::DownloadSeconds(38400, 38400) > 10.999);
  assert_true(khep::srec::DownloadSeconds(38400, 38400) < 11.001);
  assert_true(khep::srec::DownloadSeconds(1, 0) == 0.0);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_reference_records),
      cmocka_unit_test(test_parse_lower_case_hex),
      cmocka_unit_test(test_parse_errors),
      cmocka_unit_test(test_checksum_and_address_bytes),
      cmocka_unit_test(test_format_record),
      cmocka_unit_test(test_stream_parser_records_without_line_ends),
      cmocka_unit_test(test_stream_parser_errors_and_recovery),
      cmocka_unit_test(test_image_add_merge_overlap),
      cmocka_unit_test(test_validate_good_file),
      cmocka_unit_test(test_validate_bad_checksum_line),
      cmocka_unit_test(test_validate_bad_hex_and_odd_length),
      cmocka_unit_test(test_validate_address_range),
      cmocka_unit_test(test_validate_entry_range),
      cmocka_unit_test(test_validate_missing_end),
      cmocka_unit_test(test_validate_duplicate_end_and_data_after_end),
      cmocka_unit_test(test_validate_overlap_count_and_size),
      cmocka_unit_test(test_validate_collects_errors_in_order),
      cmocka_unit_test(test_validate_warnings),
      cmocka_unit_test(test_write_image_round_trip),
      cmocka_unit_test(test_validate_file_io),
      cmocka_unit_test(test_download_seconds),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
