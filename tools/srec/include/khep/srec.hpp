// khep::srec: Motorola S-records (the Khepera II's download format).
//
// Three layers, usable on their own:
//   1. Records: one record from a text line (ParseLine) or from a stream of
//      characters, one at a time, the way a robot's S-loader sees them
//      (StreamParser); FormatRecord writes one.
//   2. Image: the bytes a file loads (sorted, merged segments) plus the entry
//      address of its end record and the S0 header text.
//   3. Validation: a whole file checked before anything is sent, every
//      problem reported with its 1-based line number and a reason
//      (Validate / ValidateFile).
//
// Record format (Motorola "S-record", as objcopy -O srec writes it):
//
//   S t cc aaaa.. dd.. kk        all hex pairs, upper or lower case
//
//   t    type 0..9: 0 header, 1/2/3 data with a 16/24/32-bit address,
//        4 reserved (rejected), 5/6 record count (16/24 bit),
//        7/8/9 end with the entry address (32/24/16 bit)
//   cc   count: bytes that follow (address + data + checksum)
//   kk   checksum: one's complement of the low byte of the sum of the
//        count, address and data bytes
//
// Only an upper-case 'S' starts a record: the ROM loader hunts for it
// (khepera2-hardware.md 8.3); hex digits may be either case.
//
// Nothing here does I/O except ValidateFile (reads one file); nothing
// throws except std::bad_alloc. Not thread-safe per object; separate
// objects may be used from separate threads.
#ifndef KHEP_TOOLS_SREC_SREC_HPP_
#define KHEP_TOOLS_SREC_SREC_HPP_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace khep::srec {

// Why a record or a file was refused. Record-level codes come from
// ParseLine and StreamParser, file-level codes from Validate.
enum class Error : uint8_t {
  kOk = 0,
  // record level
  kNoStart,         // the line does not begin with 'S'
  kBadType,         // type character not 0-9, or the reserved S4
  kBadHex,          // a character that is not a hex digit inside the record
  kOddLength,       // odd number of hex digits after the type
  kLengthMismatch,  // the count byte disagrees with the bytes present
  kCountTooSmall,   // count smaller than address bytes + checksum
  kBadChecksum,     // checksum byte differs from the computed one
  // file level
  kAddressRange,   // data bytes outside the allowed address range
  kEntryRange,     // end record's entry address outside the range
  kOverlap,        // data overlaps bytes an earlier record loaded
  kEndWithData,    // an end or count record carries data bytes
  kCountMismatch,  // S5/S6 count differs from the data records before it
  kMissingEnd,     // no S7/S8/S9 record in the file
  kDuplicateEnd,   // a second end record
  kDataAfterEnd,   // any record after the end record
  kNoData,         // no data record at all
  kTooLarge,       // more data bytes than the allowed total
  kIo,             // the file could not be read
};

// Short lower-case name of an error, e.g. "bad checksum".
const char* ErrorName(Error e);

// One decoded record.
struct Record {
  uint8_t type = 0;           // 0..9 (never 4)
  uint32_t address = 0;       // data: load address; end: entry; 5/6: count
  std::vector<uint8_t> data;  // data bytes (S0: the header text)
  uint8_t checksum = 0;       // as written (always valid in a parsed record)

  bool is_header() const { return type == 0; }
  bool is_data() const { return type >= 1 && type <= 3; }
  bool is_count() const { return type == 5 || type == 6; }
  bool is_end() const { return type >= 7 && type <= 9; }
};

// Address field width in bytes of a record type: 2, 2, 3, 4, -, 2, 3, 4,
// 3, 2 for S0..S9; -1 for S4 and anything outside 0..9.
int AddressBytes(int type);

// The end record type that pairs with a data type (1->9, 2->8, 3->7), and
// back; 0 when type is not a data (or end) type.
int EndTypeFor(int data_type);
int DataTypeFor(int end_type);

// Checksum of a record: ~(count + address bytes + data bytes) & 0xFF, with
// count = addr_bytes + n + 1.
uint8_t Checksum(uint32_t address, int addr_bytes, const uint8_t* data, size_t n);

// Result of parsing one record. On error, record holds what was decoded so
// far (type at least, when the type character was valid) and column the
// 1-based character position of the problem within the trimmed line
// (0 when it concerns the whole record).
struct ParseResult {
  Error error = Error::kOk;
  std::string detail;  // human-readable reason, e.g. "checksum 0x12, computed 0x34"
  size_t column = 0;
  Record record;

  bool ok() const { return error == Error::kOk; }
};

// Parses one line holding exactly one record. Leading and trailing white
// space (including CR and LF) is ignored; anything else is part of the
// record, so trailing garbage is kLengthMismatch or kBadHex. Checks, in
// order: start 'S', type, hex digits, odd length, count vs length, count
// too small, checksum.
ParseResult ParseLine(std::string_view line);

// Character-at-a-time parser, for a loader (the simulator's S-loader)
// that, like the ROM's, reads a serial stream: it skips everything until an
// 'S' (line ends, S0 junk, noise), then reads the type, the count and
// exactly count hex pairs, and then the record is complete; no line end is
// needed. Characters between records are counted in skipped().
//
// Inside a record, CR or LF gives kLengthMismatch (record cut short) and
// any other non-hex character kBadHex; after an error (and after each
// record) the parser is back to hunting for 'S', starting with the next
// character.
class StreamParser {
 public:
  enum class Result : uint8_t {
    kMore = 0,  // need more characters
    kRecord,    // record() holds a complete, checksum-valid record
    kError,     // error() / detail() say why; the partial record is dropped
  };

  Result Feed(char c);
  void Reset();

  const Record& record() const { return record_; }
  Error error() const { return error_; }
  const std::string& detail() const { return detail_; }
  // True between the 'S' of a record and its last character.
  bool in_record() const { return state_ != State::kHunt; }
  // Characters ignored while hunting for 'S' since construction or Reset().
  uint64_t skipped() const { return skipped_; }

 private:
  enum class State : uint8_t { kHunt, kType, kBody };
  Result Fail(Error e, std::string detail);

  State state_ = State::kHunt;
  Record record_;
  Error error_ = Error::kOk;
  std::string detail_;
  std::vector<uint8_t> bytes_;  // count, address, data, checksum as read
  int hi_nibble_ = -1;          // first digit of the pair being read
  size_t need_ = 0;             // bytes still expected (after the count)
  uint64_t skipped_ = 0;
};

// Formats one record in upper-case hex, without a line end. data may be
// null when n is 0. Requires type 0..9 other than 4, an address that fits
// the type's field, and n <= 255 - address bytes - 1; otherwise returns an
// empty string.
std::string FormatRecord(int type, uint32_t address, const uint8_t* data, size_t n);

// A contiguous run of loaded bytes.
struct Segment {
  uint32_t address = 0;
  std::vector<uint8_t> bytes;
  // One past the last byte (64-bit: a segment may end at 2^32).
  uint64_t end() const { return uint64_t{address} + bytes.size(); }
};

// The memory image a file loads: segments sorted by address and merged
// when contiguous, the entry address of the end record, the S0 text.
class Image {
 public:
  // Adds n bytes at address. Returns false, and adds nothing, when any of
  // them overlaps bytes already present or the run passes 2^32.
  bool Add(uint32_t address, const uint8_t* data, size_t n);
  bool Add(uint32_t address, const std::vector<uint8_t>& data) {
    return Add(address, data.data(), data.size());
  }

  const std::vector<Segment>& segments() const { return segments_; }
  bool empty() const { return segments_.empty(); }
  // Total loaded bytes.
  size_t size_bytes() const;
  // Lowest loaded address and one past the highest; 0 and 0 when empty.
  uint32_t low() const;
  uint64_t high_end() const;
  // The byte at addr, if loaded.
  std::optional<uint8_t> ByteAt(uint32_t addr) const;

  std::optional<uint32_t> entry;  // from the end record, if any
  std::string header;             // S0 data as text (may be empty)

 private:
  std::vector<Segment> segments_;
};

// Writes an image as S-records (upper-case hex, one string per record, no
// line ends): an S0 with the header text (if not empty), the data records
// with data_type (1, 2 or 3) and at most bytes_per_record data bytes each,
// an optional S5 count, and the matching end record with the entry (0 when
// the image has none). Returns an empty vector when an address does not fit
// data_type or bytes_per_record is 0 or too long for one record.
struct WriteOptions {
  int data_type = 3;
  size_t bytes_per_record = 16;  // objcopy's default
  bool count_record = false;
};
std::vector<std::string> WriteImage(const Image& image, const WriteOptions& options = {});

// A half-open address range [begin, end).
struct AddressRange {
  uint32_t begin = 0;
  uint64_t end = 0;  // one past the last valid byte
  bool Contains(uint32_t address, size_t n = 1) const {
    return address >= begin && uint64_t{address} + n <= end;
  }
  uint64_t size() const { return end > begin ? end - begin : 0; }
};

// User RAM of the Khepera II: images load at 0x108000 (BCR images and
// ours), the startup code puts the stack top at 0x140000 (sheet 8.4).
// UNCERTAIN: no K-Team document gives the memory map; 0x13FFFF as the last
// byte is the sheet's assumption from the stack top. Override it in
// ValidateOptions where a robot differs.
inline constexpr AddressRange kUserRam{0x108000u, 0x140000u};

// One problem found by Validate. line is 1-based; 0 means the file as a
// whole (missing end record, no data, too large, unreadable).
struct Issue {
  size_t line = 0;
  Error error = Error::kOk;
  std::string message;  // reason with details, without the line number
};
// "line 12: bad checksum: checksum 0x12, computed 0x34", or
// "file: missing end record: ..." for line 0.
std::string ToString(const Issue& issue);

// A record as it appears in the file.
struct FileRecord {
  size_t line = 0;   // 1-based
  std::string text;  // the record's characters, trimmed, no line end
  Record record;
};

struct ValidateOptions {
  AddressRange range = kUserRam;  // every data byte and the entry
  size_t max_bytes = 0;           // total data limit; 0: range.size()
  size_t max_errors = 20;         // stop collecting after this many
};

struct FileReport {
  std::vector<Issue> errors;        // in line order (file-level ones last)
  bool errors_truncated = false;    // more than max_errors: the rest unlisted
                                    // and the file-level checks skipped
  std::vector<Issue> warnings;      // suspicious but loadable
  std::vector<FileRecord> records;  // every valid record, in file order
  Image image;                      // what the valid data records load
  size_t lines = 0;                 // lines in the file
  size_t data_records = 0;
  // Characters a download sends: each record's text plus one LF.
  size_t download_bytes = 0;

  bool ok() const { return errors.empty(); }
};

// Checks a whole file's text: every record parses (checksum included),
// every data byte lies in options.range, no two records load the same
// byte, exactly one end record (S7/S8/S9), nothing after it, its entry in
// the range, S5/S6 counts right, some data and no more than max_bytes.
// Blank lines are ignored. Warnings: no S0 header, data types mixed, end
// type not the one matching the data type, entry outside the loaded bytes.
FileReport Validate(std::string_view text, const ValidateOptions& options = {});

// Reads path and validates it; an unreadable file gives one kIo error.
FileReport ValidateFile(const std::string& path, const ValidateOptions& options = {});

// Download time of bytes characters at baud with 8N2 framing (11 bits a
// character), in seconds.
inline double DownloadSeconds(size_t bytes, int baud) {
  return baud > 0 ? static_cast<double>(bytes) * 11.0 / baud : 0.0;
}

}  // namespace khep::srec

#endif  // KHEP_TOOLS_SREC_SREC_HPP_
