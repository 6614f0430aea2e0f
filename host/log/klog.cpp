#include "khep/log/klog.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include "khep/link/protocol.hpp"

namespace khep::log {
namespace {

const uint8_t kMagic[8] = {'K', 'L', 'O', 'G', '\r', '\n', 0x1a, '\n'};

struct Crc32Table {
  uint32_t v[256];
  Crc32Table() {
    for (uint32_t i = 0; i < 256; i++) {
      uint32_t c = i;
      for (int k = 0; k < 8; k++) {
        c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      }
      v[i] = c;
    }
  }
  // The register after one more byte (reflected, no pre- or post-inversion).
  uint32_t Step(uint32_t reg, uint8_t byte) const { return v[(reg ^ byte) & 0xffu] ^ (reg >> 8); }
};

const Crc32Table& Table() {
  static const Crc32Table table;
  return table;
}

// A 32 x 32 matrix over GF(2) as its columns: the image of bit j is m[j].
uint32_t Apply(const uint32_t* m, uint32_t v) {
  uint32_t out = 0;
  for (int j = 0; v != 0; ++j, v >>= 1) {
    if (v & 1u) out ^= m[j];
  }
  return out;
}

void PutU64(uint8_t* p, uint64_t v) {
  khep_put_u32(p, static_cast<uint32_t>(v));
  khep_put_u32(p + 4, static_cast<uint32_t>(v >> 32));
}

uint64_t GetU64(const uint8_t* p) {
  uint32_t lo, hi;
  khep_get_u32(p, &lo);
  khep_get_u32(p + 4, &hi);
  return static_cast<uint64_t>(hi) << 32 | lo;
}

}  // namespace

uint32_t Crc32(const uint8_t* data, size_t len, uint32_t crc) {
  const Crc32Table& table = Table();
  crc = ~crc;
  for (size_t i = 0; i < len; i++) {
    crc = table.Step(crc, data[i]);
  }
  return ~crc;
}

RangeCrc::RangeCrc(const std::vector<uint8_t>& bytes) : bytes_(bytes) {
  const Crc32Table& table = Table();
  for (int j = 0; j < 32; ++j) zeros_[0][j] = table.Step(1u << j, 0);
  for (int k = 1; k < kShiftLevels; ++k) {
    for (int j = 0; j < 32; ++j) zeros_[k][j] = Apply(zeros_[k - 1], zeros_[k - 1][j]);
  }
}

uint32_t RangeCrc::Shift(uint32_t reg, size_t n) const {
  for (int k = 0; n != 0 && k < kShiftLevels; ++k, n >>= 1) {
    if (n & 1u) reg = Apply(zeros_[k], reg);
  }
  return reg;
}

uint32_t RangeCrc::Of(size_t a, size_t b) {
  if (b > bytes_.size() || a > b) return 0;
  if (b - a >= (size_t{1} << kShiftLevels)) return Crc32(&bytes_[a], b - a);
  if (states_.empty() || a < base_) {
    base_ = a;
    states_.assign(1, 0);
  } else if (a - base_ > kKeepBytes) {
    // The registers below a are not asked for again: drop them.
    states_.erase(states_.begin(), states_.begin() + static_cast<std::ptrdiff_t>(a - base_));
    base_ = a;
  }
  const Crc32Table& table = Table();
  while (base_ + states_.size() <= b) {
    const size_t at = base_ + states_.size() - 1;
    states_.push_back(table.Step(states_.back(), bytes_[at]));
  }
  // The register over [a, b) from 0xFFFFFFFF is the register after b xor
  // the one after a carried over b - a zero bytes (the CRC is linear).
  const uint32_t after_a = states_[a - base_];
  const uint32_t after_b = states_[b - base_];
  return ~(after_b ^ Shift(after_a ^ 0xFFFFFFFFu, b - a));
}

std::vector<uint8_t> EncodeHeader(const KlogHeader& h) {
  std::vector<uint8_t> b(kKlogHeaderLen, 0);
  std::memcpy(b.data(), kMagic, 8);
  khep_put_u16(&b[8], h.format_version);
  khep_put_u16(&b[10], static_cast<uint16_t>(kKlogHeaderLen));
  khep_put_u16(&b[12], h.proto_version);
  khep_put_u16(&b[14], 0);
  khep_put_u32(&b[16], h.schema_hash);
  PutU64(&b[20], h.start_unix_us);
  khep_put_u32(&b[28], Crc32(b.data(), 28));
  return b;
}

std::vector<uint8_t> EncodeRecord(const link::Record& r) {
  size_t n = r.data.size() < kKlogMaxData ? r.data.size() : kKlogMaxData;
  std::vector<uint8_t> b(kKlogRecordOverhead + n);
  khep_put_u16(&b[0], static_cast<uint16_t>(14 + n));
  b[2] = static_cast<uint8_t>(r.kind);
  b[3] = r.has_robot_t ? 1 : 0;
  PutU64(&b[4], r.host_us);
  khep_put_u32(&b[12], r.robot_t_ms);
  if (n) {
    std::memcpy(&b[16], r.data.data(), n);
  }
  khep_put_u32(&b[16 + n], Crc32(b.data(), 16 + n));
  return b;
}

KlogWriter::~KlogWriter() { Close(); }

bool KlogWriter::Create(const std::string& path, std::string* error) {
  Close();
  write_errno_ = 0;
  sync_errno_ = 0;
  records_ = 0;
  dropped_records_ = 0;
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = "cannot create log " + path + ": " + std::strerror(errno);
    return false;
  }
  KlogHeader h;
  h.proto_version = KHEP_PROTO_VERSION;
  h.schema_hash = KHEP_SCHEMA_HASH;
  struct timeval tv;
  gettimeofday(&tv, nullptr);
  h.start_unix_us = static_cast<uint64_t>(tv.tv_sec) * 1000000u + static_cast<uint64_t>(tv.tv_usec);
  std::vector<uint8_t> b = EncodeHeader(h);
  if (::write(fd, b.data(), b.size()) != static_cast<ssize_t>(b.size()) || ::fdatasync(fd) != 0) {
    *error = "cannot write log header to " + path + ": " + std::strerror(errno);
    ::close(fd);
    ::unlink(path.c_str());
    return false;
  }
  // The file's entry in its folder, so a power cut does not lose the log
  // itself.
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
  fd_ = fd;
  path_ = path;
  bytes_ = b.size();
  return true;
}

bool KlogWriter::Append(const std::string& path, uint64_t whole_bytes, std::string* error) {
  Close();
  write_errno_ = 0;
  sync_errno_ = 0;
  records_ = 0;
  dropped_records_ = 0;
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) {
    *error = "cannot open log " + path + " to continue it: " + std::strerror(errno);
    return false;
  }
  // A torn last record (a crash mid-write) goes: the new records follow
  // the last whole one.
  if (whole_bytes < kKlogHeaderLen || ::ftruncate(fd, static_cast<off_t>(whole_bytes)) != 0 ||
      ::fdatasync(fd) != 0) {
    *error = "cannot continue log " + path + ": " +
             (whole_bytes < kKlogHeaderLen ? std::string("no header") : std::strerror(errno));
    ::close(fd);
    return false;
  }
  fd_ = fd;
  path_ = path;
  bytes_ = whole_bytes;
  return true;
}

bool KlogWriter::SyncEvery(int period_ms) {
  if (fd_ < 0 || period_ms <= 0) return false;
  if (sync_thread_.joinable()) return true;
  sync_stop_ = false;
  const int fd = fd_;
  try {
    sync_thread_ = std::thread([this, fd, period_ms] {
      std::unique_lock<std::mutex> lock(sync_mutex_);
      while (!sync_wake_.wait_for(lock, std::chrono::milliseconds(period_ms),
                                  [this] { return sync_stop_; })) {
        lock.unlock();
        if (::fdatasync(fd) != 0 && errno != EINTR && sync_errno_.load() == 0) sync_errno_ = errno;
        lock.lock();
      }
    });
  } catch (const std::system_error&) {
    return false;
  }
  return true;
}

void KlogWriter::StopSyncThread() {
  if (!sync_thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(sync_mutex_);
    sync_stop_ = true;
  }
  sync_wake_.notify_all();
  sync_thread_.join();
}

void KlogWriter::OnRecord(const link::Record& r) {
  if (fd_ < 0) {
    return;
  }
  if (failed()) {
    dropped_records_++;
    return;
  }
  std::vector<uint8_t> b = EncodeRecord(r);
  // One write(2) unless the disk takes only part of it; then the next one
  // says why (ENOSPC, EFBIG).
  size_t done = 0;
  while (done < b.size()) {
    const ssize_t n = ::write(fd_, b.data() + done, b.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      write_errno_ = n < 0 ? errno : EIO;
      // The part of this record that did fit is a torn record: cut it off,
      // so the log ends on its last whole record whatever comes after. (If
      // that fails too, every reader still skips a torn tail.)
      const int cut = ::ftruncate(fd_, static_cast<off_t>(bytes_));
      (void)cut;
      dropped_records_++;
      return;
    }
    done += static_cast<size_t>(n);
  }
  records_++;
  bytes_ += b.size();
}

std::string KlogWriter::error() const {
  const int e = write_errno_ != 0 ? write_errno_ : sync_errno_.load();
  if (e == 0) return "";
  const char* what = write_errno_ != 0 ? "write failed" : "fdatasync failed";
  return path_ + ": " + what + " after " + std::to_string(records_) + " records (" +
         std::to_string(bytes_) + " bytes): " + std::strerror(e);
}

void KlogWriter::Close() {
  StopSyncThread();
  if (fd_ >= 0) {
    if (::fdatasync(fd_) != 0 && sync_errno_.load() == 0 && write_errno_ == 0) {
      sync_errno_ = errno;
    }
    if (::close(fd_) != 0 && sync_errno_.load() == 0 && write_errno_ == 0) sync_errno_ = errno;
    fd_ = -1;
  }
}

bool KlogReader::Open(const std::string& path, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    *error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    *error = path + ": cannot stat: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  if (S_ISDIR(st.st_mode)) {
    *error = path + ": is a directory, not a .klog";
    ::close(fd);
    return false;
  }
  // A pipe or a device has no size: read it to its end, up to the limit,
  // so an endless source cannot take all memory.
  std::vector<uint8_t> bytes;
  if (S_ISREG(st.st_mode)) bytes.reserve(static_cast<size_t>(st.st_size));
  uint8_t buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      *error = path + ": read failed at byte " + std::to_string(bytes.size()) + ": " +
               std::strerror(errno);
      ::close(fd);
      return false;
    }
    if (n == 0) break;
    if (bytes.size() + static_cast<size_t>(n) > kKlogMaxReadBytes) {
      *error = path + ": larger than " + std::to_string(kKlogMaxReadBytes >> 20) +
               " MiB, the most this reader holds";
      ::close(fd);
      return false;
    }
    bytes.insert(bytes.end(), buf, buf + n);
  }
  ::close(fd);
  path_ = path;
  return OpenBytes(std::move(bytes), error);
}

bool KlogReader::OpenBytes(std::vector<uint8_t> bytes, std::string* error) {
  bytes_ = std::move(bytes);
  if (bytes_.size() < kKlogHeaderLen || std::memcmp(bytes_.data(), kMagic, 8) != 0) {
    *error = path_ + ": not a .klog (bad magic)";
    return false;
  }
  khep_get_u16(&bytes_[8], &header_.format_version);
  khep_get_u16(&bytes_[10], &header_.header_len);
  if (header_.format_version != kKlogFormatVersion) {
    *error = path_ + ": .klog format version " + std::to_string(header_.format_version) +
             ", this khepd reads " + std::to_string(kKlogFormatVersion);
    return false;
  }
  uint32_t crc;
  khep_get_u32(&bytes_[28], &crc);
  if (header_.header_len < kKlogHeaderLen || header_.header_len > bytes_.size() ||
      crc != Crc32(bytes_.data(), 28)) {
    *error = path_ + ": corrupt .klog header";
    return false;
  }
  khep_get_u16(&bytes_[12], &header_.proto_version);
  khep_get_u32(&bytes_[16], &header_.schema_hash);
  header_.start_unix_us = GetU64(&bytes_[20]);
  Scan();
  return true;
}

void KlogReader::Rewind() {
  next_ = 0;
  pos_ = header_.header_len;
}

size_t KlogReader::RecordAt(size_t off, link::Record* out, RangeCrc* range) const {
  size_t left = bytes_.size() - off;
  if (left < kKlogRecordOverhead) {
    return 0;
  }
  const uint8_t* p = &bytes_[off];
  uint16_t len;
  khep_get_u16(p, &len);
  if (len < 14 || p[2] < 1 || p[2] > 5 || p[3] > 1) {
    return 0;
  }
  size_t total = 2u + len + 4u;
  if (total > left) {
    return 0;
  }
  uint32_t crc;
  khep_get_u32(p + 2 + len, &crc);
  if (crc != (range ? range->Of(off, off + 2u + len) : Crc32(p, 2u + len))) {
    return 0;
  }
  if (out) {
    out->kind = static_cast<link::RecordKind>(p[2]);
    out->has_robot_t = (p[3] & 1u) != 0;
    out->host_us = GetU64(p + 4);
    khep_get_u32(p + 12, &out->robot_t_ms);
    out->data.assign(p + 16, p + 2 + len);
  }
  return total;
}

size_t KlogReader::HeaderAt(size_t off) const {
  if (bytes_.size() - off < kKlogHeaderLen || std::memcmp(&bytes_[off], kMagic, 8) != 0) {
    return 0;
  }
  uint16_t len;
  uint32_t crc;
  khep_get_u16(&bytes_[off + 10], &len);
  khep_get_u32(&bytes_[off + 28], &crc);
  if (len < kKlogHeaderLen || len > bytes_.size() - off || crc != Crc32(&bytes_[off], 28)) {
    return 0;
  }
  return len;
}

void KlogReader::AddSkip(KlogSkipWhy why, size_t from, size_t to) {
  KlogSkip k;
  k.why = why;
  k.offset_bytes = from;
  k.bytes = to - from;
  k.tail = to == bytes_.size();
  if (why == KlogSkipWhy::kBadFrame) {
    k.records = 1;
    k.records_exact = true;
  } else if (why != KlogSkipWhy::kSecondHeader) {
    // Follow the lengths of what look like record headers: a stretch whose
    // lengths lead exactly to its end held that many records.
    size_t q = from;
    while (q + 4 <= to) {
      uint16_t len;
      khep_get_u16(&bytes_[q], &len);
      if (len < 14 || bytes_[q + 2] < 1 || bytes_[q + 2] > 5 || bytes_[q + 3] > 1) break;
      k.records++;
      q += 2u + len + 4u;
    }
    k.records_exact = k.records > 0 && (q == to || (k.tail && q > to));
    // Fewer bytes than a length and a kind at the end: a piece of one record.
    if (k.records == 0 && why == KlogSkipWhy::kIncomplete) k.records_exact = true;
    if (k.records == 0) k.records = 1;  // something was written there
  }
  if (k.tail) {
    damage_.torn_tail_bytes += k.bytes;
  } else {
    damage_.corrupt_records++;
    damage_.corrupt_bytes += k.bytes;
  }
  damage_.records_lost += k.records;
  if (damage_.skips.size() < KlogDamage::kMaxListed) {
    damage_.skips.push_back(k);
  } else {
    damage_.unlisted++;
  }
}

namespace {

// A frame record whose frame khepd could have logged: it decodes.
bool FrameDecodes(const link::Record& r) {
  if (r.kind != link::RecordKind::kRxFrame && r.kind != link::RecordKind::kTxFrame) return true;
  const std::optional<::khep_frame> f = link::FrameOf(r);
  return f && link::Decode(*f);
}

}  // namespace

void KlogReader::Scan() {
  offsets_.clear();
  damage_ = KlogDamage{};
  size_t pos = header_.header_len;
  // Another protocol's frames decode differently: only this build's are checked.
  const bool check_frames =
      header_.proto_version == KHEP_PROTO_VERSION && header_.schema_hash == KHEP_SCHEMA_HASH;
  link::Record r;
  RangeCrc range(bytes_);  // for the resynchronisation below
  while (pos < bytes_.size()) {
    if (size_t n = RecordAt(pos, &r)) {
      if (check_frames && !FrameDecodes(r)) {
        AddSkip(KlogSkipWhy::kBadFrame, pos, pos + n);
      } else {
        offsets_.push_back(pos);
      }
      pos += n;
      continue;
    }
    if (size_t h = HeaderAt(pos)) {
      AddSkip(KlogSkipWhy::kSecondHeader, pos, pos + h);
      pos += h;
      continue;
    }
    KlogSkipWhy why = KlogSkipWhy::kIncomplete;
    const size_t left = bytes_.size() - pos;
    if (left >= 4) {
      const uint8_t* p = &bytes_[pos];
      uint16_t len;
      khep_get_u16(p, &len);
      if (len < 14 || p[2] < 1 || p[2] > 5 || p[3] > 1) {
        why = KlogSkipWhy::kBadRecord;
      } else if (2u + len + 4u <= left) {
        why = KlogSkipWhy::kBadCrc;
      }
    }
    // Damaged here: the next whole record or header, if any.
    size_t next = pos + 1;
    while (next < bytes_.size() && RecordAt(next, nullptr, &range) == 0 && HeaderAt(next) == 0) {
      next++;
    }
    AddSkip(why, pos, next);
    pos = next;
  }
  Rewind();
}

std::optional<link::Record> KlogReader::Next() {
  if (next_ >= offsets_.size()) {
    return std::nullopt;
  }
  link::Record r;
  pos_ = offsets_[next_] + RecordAt(offsets_[next_], &r);
  next_++;
  return r;
}

std::string FormatDamage(const std::string& prefix, const std::string& path, const KlogDamage& d) {
  if (!d.any()) {
    return "";
  }
  std::string out;
  const std::string head = prefix + ": " + path + ": ";
  for (const KlogSkip& k : d.skips) {
    const char* what = "";
    switch (k.why) {
      case KlogSkipWhy::kBadCrc:
        what = "a record whose CRC fails";
        break;
      case KlogSkipWhy::kBadRecord:
        what = "bytes that are no record (impossible length, kind or flags)";
        break;
      case KlogSkipWhy::kIncomplete:
        what = "a record cut short by the end of the file";
        break;
      case KlogSkipWhy::kBadFrame:
        what = "a whole record whose frame does not decode (khepd logs none such)";
        break;
      case KlogSkipWhy::kSecondHeader:
        what = "a second .klog header (logs concatenated: what follows is another run's)";
        break;
    }
    out += head + (k.tail ? "torn tail" : "damaged") + " at byte " +
           std::to_string(k.offset_bytes) + ": " + what + ": ";
    if (k.why != KlogSkipWhy::kSecondHeader) {
      out += (k.records_exact ? "" : "at least ") + std::to_string(k.records) +
             (k.records == 1 ? " record, " : " records, ");
    }
    out += std::to_string(k.bytes) + " bytes skipped\n";
  }
  if (d.unlisted) {
    out += head + std::to_string(d.unlisted) + " more damaged stretches not listed\n";
  }
  const uint64_t stretches = d.corrupt_records + (d.torn_tail_bytes ? 1 : 0);
  const std::string records = d.records_lost == 0
                                  ? "no record"
                                  : "at least " + std::to_string(d.records_lost) +
                                        (d.records_lost == 1 ? " record" : " records");
  out += head + "damage: " + std::to_string(stretches) +
         (stretches == 1 ? " stretch" : " stretches") + " skipped, " + records + " and " +
         std::to_string(d.corrupt_bytes + d.torn_tail_bytes) +
         " bytes lost; every whole record was read\n";
  return out;
}

}  // namespace khep::log
