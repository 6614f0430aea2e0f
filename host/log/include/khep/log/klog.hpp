// The .klog: an append-only record of everything a khepd run sent and
// received (DESIGN.md 3), so any run can be replayed through the same
// pipeline.
//
// File layout, all integers little-endian:
//
//   header (32 bytes)
//     0  magic      "KLOG\r\n\x1a\n" (catches text-mode and truncating
//                    transfers, as PNG's signature does)
//     8  u16        format version, kKlogFormatVersion
//    10  u16        header length in bytes (32); readers skip what they do
//                   not know, so later versions may grow it
//    12  u16        KHEP_PROTO_VERSION of the writer
//    14  u16        reserved, 0
//    16  u32        KHEP_SCHEMA_HASH of the writer
//    20  u64        wall-clock start, microseconds since 1970 (information
//                   only: nothing replays from it)
//    28  u32        CRC-32 of bytes 0..27
//   records, back to back
//     0  u16 len    bytes from kind to the end of data (14 + data size)
//     2  u8         kind (link::RecordKind)
//     3  u8         flags: bit 0 = robot time valid
//     4  u64        host time, microseconds since the log started
//    12  u32        robot time, ms (firmware t_ms; stock: synthesised)
//    16  data[len - 14]
//     .  u32        CRC-32 (IEEE 802.3, reflected, as zlib) of len..data
//
// Record kinds are link::RecordKind (1..5); kEvent records carry a
// link::EventType (1..6) or, written by khepd's run loop, an operator input
// (type 7: the food key, input_record.hpp), which readers that do not know
// it skip as an event of no known type.
//
// Each record is written with one write(2), so a crash can tear only the
// last one; a write that fails (a full disk, a file size limit) is cut off
// again with ftruncate(2), so the file ends on its last whole record. A
// killed khepd loses nothing it wrote (the kernel holds it); a power cut
// loses what is not on the disk yet: KlogWriter::SyncEvery() bounds that.
// The reader detects a torn tail (the record does not fit or its CRC fails
// and nothing valid follows) and skips it; a corrupt record in the middle
// is skipped by scanning for the next record whose CRC holds, and a second
// header (logs concatenated) is stepped over. Every stretch skipped is
// reported (KlogDamage, FormatDamage).
#ifndef KHEP_HOST_LOG_KLOG_HPP_
#define KHEP_HOST_LOG_KLOG_HPP_

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "khep/link/record.hpp"

namespace khep::log {

inline constexpr uint16_t kKlogFormatVersion = 1;
inline constexpr size_t kKlogHeaderLen = 32;
inline constexpr size_t kKlogRecordOverhead = 20;  // len, kind..robot_t, crc
inline constexpr size_t kKlogMaxData = 0xFFFF - 14;
// How often `khepd run` has the klog's data put on the disk (fdatasync(2)):
// what a power cut or a kernel crash can lose.
inline constexpr int kKlogSyncPeriodMs = 1000;
// The largest log a reader takes (it holds the whole file; an 8-hour 50 Hz
// run is about 120 MB).
inline constexpr size_t kKlogMaxReadBytes = size_t{2} << 30;

// CRC-32 (poly 0xEDB88320 reflected, init and final xor 0xFFFFFFFF).
uint32_t Crc32(const uint8_t* data, size_t len, uint32_t crc = 0);

// Crc32() of any stretch [a, b) of a byte string, for a scan that asks at
// every offset: a reader resynchronising past damage asks whether a record
// starts at each byte, and a record's CRC covers up to 64 kB, so bytes that
// look like record headers everywhere (a crafted log) would cost 64 kB of
// CRC per byte. The CRC register is linear over GF(2): the register after
// b is the one after a carried over b - a zero bytes (log2(b - a) 32 x 32
// matrix products) xor the stretch's own part, so with the register after
// every byte kept (4 bytes each, from the first a asked, dropped behind a
// as it moves on) each answer costs O(log(b - a)) after O(1) amortised
// bytes of CRC. Stretches of 128 kB or more are plain Crc32() calls.
class RangeCrc {
 public:
  explicit RangeCrc(const std::vector<uint8_t>& bytes);  // bytes must outlive it
  // Crc32(&bytes[a], b - a); 0 when [a, b) is not inside bytes. Fastest
  // when a never decreases between calls (a smaller a starts afresh).
  uint32_t Of(size_t a, size_t b);

 private:
  static constexpr int kShiftLevels = 17;  // shifts of 2^0 .. 2^16 zero bytes
  static constexpr size_t kKeepBytes = size_t{1} << 20;
  uint32_t Shift(uint32_t reg, size_t n) const;  // reg carried over n zero bytes

  const std::vector<uint8_t>& bytes_;
  size_t base_ = 0;               // the offset states_[0] is the register at
  std::vector<uint32_t> states_;  // register at base_ + i (from 0 at base_)
  uint32_t zeros_[kShiftLevels][32];
};

struct KlogHeader {
  uint16_t format_version = kKlogFormatVersion;
  uint16_t header_len = kKlogHeaderLen;
  uint16_t proto_version = 0;
  uint32_t schema_hash = 0;
  uint64_t start_unix_us = 0;
};

// Bytes of one record as stored (for the writer and for tests).
std::vector<uint8_t> EncodeRecord(const link::Record& r);
std::vector<uint8_t> EncodeHeader(const KlogHeader& h);

// Writes a new .klog. Each OnRecord() is one write(2) on an O_APPEND file.
// Records whose data exceed kKlogMaxData are truncated (never happens for
// frames; a huge config text would be cut).
//
// The first failed write (or fdatasync) ends the log: the bytes of the
// record that did not fit are cut off again, nothing more is written (a
// log with a hole would replay differently from the run), later records
// are counted as dropped, and failed() turns true with error() naming the
// file and the errno text. The owner checks failed() and stops the robot.
class KlogWriter final : public link::RecordTap {
 public:
  KlogWriter() = default;
  ~KlogWriter() override;
  KlogWriter(const KlogWriter&) = delete;
  KlogWriter& operator=(const KlogWriter&) = delete;

  // Creates path (it must not exist: a log is never overwritten), writes
  // the header with this build's protocol version and schema hash and
  // syncs it and the folder's entry to the disk. Returns false with *error
  // set on failure.
  bool Create(const std::string& path, std::string* error);
  // Opens an existing log to continue it (`khepd run --resume`): what
  // follows its first whole_bytes (the end of its last whole record, from a
  // KlogReader) is cut off, and records are appended after it. Returns
  // false with *error naming the file on failure.
  bool Append(const std::string& path, uint64_t whole_bytes, std::string* error);
  // From now on a thread of the writer calls fdatasync(2) on the log every
  // period_ms (> 0), so a power cut loses at most about that much; the
  // writing thread never waits for the disk. A failed sync fails the log.
  // False when the thread cannot be started (the log is then synced only
  // when closed).
  bool SyncEvery(int period_ms);
  void OnRecord(const link::Record& r) override;
  // Stops the sync thread, syncs and closes the log. A failed final sync
  // or close fails the log (failed()).
  void Close();
  bool ok() const { return fd_ >= 0 && !failed(); }
  // A write, sync or close of the log failed: the log ends before it.
  bool failed() const { return write_errno_ != 0 || sync_errno_.load() != 0; }
  // "PATH: write failed after N records (B bytes): <errno text>"; empty
  // while !failed().
  std::string error() const;
  uint64_t records() const { return records_; }
  uint64_t bytes() const { return bytes_; }
  // Records not written because the log had failed.
  uint64_t dropped_records() const { return dropped_records_; }
  const std::string& path() const { return path_; }

 private:
  void StopSyncThread();

  int fd_ = -1;
  std::string path_;
  uint64_t records_ = 0;
  uint64_t bytes_ = 0;
  uint64_t dropped_records_ = 0;
  int write_errno_ = 0;             // the failed write's errno (0: none)
  std::atomic<int> sync_errno_{0};  // a failed fdatasync's or close's errno
  std::thread sync_thread_;
  std::mutex sync_mutex_;
  std::condition_variable sync_wake_;
  bool sync_stop_ = false;  // under sync_mutex_
};

// Why the reader skipped a stretch of bytes.
enum class KlogSkipWhy : uint8_t {
  kBadCrc,        // a record whose length fits but whose CRC fails (bits changed)
  kBadRecord,     // no record header there: impossible length, kind or flags
  kIncomplete,    // a record that runs past the end of the file (a write cut short)
  kSecondHeader,  // another .klog's header mid-file: logs concatenated
  kBadFrame,      // a whole record whose frame does not decode: khepd logs only frames that
                  // do (checked when the log's protocol and schema are this build's)
};

// One stretch the reader skipped: [offset_bytes, offset_bytes + bytes).
struct KlogSkip {
  KlogSkipWhy why = KlogSkipWhy::kBadRecord;
  uint64_t offset_bytes = 0;
  uint64_t bytes = 0;
  // Records lost in it, counted by following their lengths; exact when
  // those lengths lead exactly to the next whole record (or the end of the
  // file), else a lower bound. A second header holds no record.
  uint64_t records = 0;
  bool records_exact = false;
  bool tail = false;  // nothing whole follows: the log's torn tail
};

// Everything the reader had to skip, found when the log is opened, so it is
// the same report whichever reader (replay, log info, log export) prints it
// and however far that reader reads.
struct KlogDamage {
  uint64_t torn_tail_bytes = 0;  // after the last whole record
  uint64_t corrupt_records = 0;  // stretches skipped mid-file
  uint64_t corrupt_bytes = 0;    // bytes skipped with them
  uint64_t records_lost = 0;     // sum of KlogSkip::records (a lower bound)
  // The first kMaxListed stretches, in file order; `unlisted` counts the
  // rest, so a log of garbage keeps this small.
  static constexpr size_t kMaxListed = 64;
  std::vector<KlogSkip> skips;
  uint64_t unlisted = 0;

  bool any() const { return torn_tail_bytes || corrupt_records; }
};

// The damage report, one line per stretch skipped and a last line of
// totals, each beginning "PREFIX: PATH: " (PREFIX: the program), e.g.
//   khepd: run/khepd.klog: damaged at byte 4096: a record whose CRC fails: 1 record, 58 bytes
//   skipped
// Empty when d has no damage. All readers of a .klog print it the same way.
std::string FormatDamage(const std::string& prefix, const std::string& path, const KlogDamage& d);

// Reads a whole .klog into memory (a 50 Hz log grows about 4 kB/s). Open()
// finds every whole record and every stretch it must skip: a corrupt record
// mid-file is skipped by scanning for the next record whose CRC holds, a
// second header (two logs concatenated) is stepped over, and a torn tail is
// what follows the last whole record.
class KlogReader {
 public:
  // Reads path and checks the header (magic, version, CRC). Returns false
  // with *error naming the file and the problem.
  bool Open(const std::string& path, std::string* error);
  // Same from bytes already in memory (tests).
  bool OpenBytes(std::vector<uint8_t> bytes, std::string* error);

  // The next whole record, or std::nullopt at the end.
  std::optional<link::Record> Next();
  // Back to the first record (damage() stays: it is the file's).
  void Rewind();

  const KlogHeader& header() const { return header_; }
  // What Open() had to skip, over the whole file.
  const KlogDamage& damage() const { return damage_; }
  const std::string& path() const { return path_; }
  uint64_t size_bytes() const { return bytes_.size(); }
  // Whole records in the file.
  uint64_t records() const { return offsets_.size(); }
  // Offset of the byte after the last record returned.
  size_t offset() const { return pos_; }

 private:
  // Parses a record at off; returns its total size, or 0 if none is there.
  // With range, its CRC comes from there (the resynchronisation's scan).
  size_t RecordAt(size_t off, link::Record* out, RangeCrc* range = nullptr) const;
  // A second .klog header at off: its length, or 0.
  size_t HeaderAt(size_t off) const;
  // Finds every record and every stretch skipped (from Open).
  void Scan();
  void AddSkip(KlogSkipWhy why, size_t from, size_t to);

  std::vector<uint8_t> bytes_;
  std::string path_ = "(memory)";
  KlogHeader header_;
  KlogDamage damage_;
  std::vector<size_t> offsets_;  // of every whole record, in file order
  size_t next_ = 0;              // index into offsets_
  size_t pos_ = 0;
};

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_KLOG_HPP_
