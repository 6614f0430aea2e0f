// Records, the stream parser and the writer (see khep/srec.hpp).
#include "khep/srec.hpp"

#include <cstdio>

namespace khep::srec {
namespace {

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

std::string Hex2(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", v & 0xFFu);
  return buf;
}

std::string Printable(char c) {
  if (c >= 0x20 && c < 0x7F) return std::string("'") + c + "'";
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned char>(c));
  return buf;
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// Decodes count..checksum (bytes[0] is the count) of a record of type into
// r; the caller has checked the count against the length.
ParseResult Decode(int type, const std::vector<uint8_t>& bytes) {
  ParseResult res;
  res.record.type = static_cast<uint8_t>(type);
  const int ab = AddressBytes(type);
  const size_t count = bytes[0];
  if (count < static_cast<size_t>(ab) + 1) {
    res.error = Error::kCountTooSmall;
    res.detail = "count " + std::to_string(count) + " is less than the " + std::to_string(ab) +
                 " address bytes + checksum of S" + std::to_string(type);
    return res;
  }
  uint32_t address = 0;
  for (int i = 0; i < ab; i++) address = (address << 8) | bytes[1 + i];
  const size_t n = count - static_cast<size_t>(ab) - 1;
  res.record.address = address;
  res.record.data.assign(bytes.begin() + 1 + ab, bytes.begin() + 1 + ab + n);
  res.record.checksum = bytes[count];
  const uint8_t want = Checksum(address, ab, res.record.data.data(), n);
  if (want != res.record.checksum) {
    res.error = Error::kBadChecksum;
    res.detail = "checksum " + Hex2(res.record.checksum) + ", computed " + Hex2(want);
  }
  return res;
}

}  // namespace

const char* ErrorName(Error e) {
  switch (e) {
    case Error::kOk:
      return "ok";
    case Error::kNoStart:
      return "not a record";
    case Error::kBadType:
      return "bad record type";
    case Error::kBadHex:
      return "bad hex";
    case Error::kOddLength:
      return "odd length";
    case Error::kLengthMismatch:
      return "length mismatch";
    case Error::kCountTooSmall:
      return "count too small";
    case Error::kBadChecksum:
      return "bad checksum";
    case Error::kAddressRange:
      return "address out of range";
    case Error::kEntryRange:
      return "entry out of range";
    case Error::kOverlap:
      return "overlapping data";
    case Error::kEndWithData:
      return "data in end or count record";
    case Error::kCountMismatch:
      return "record count mismatch";
    case Error::kMissingEnd:
      return "missing end record";
    case Error::kDuplicateEnd:
      return "duplicate end record";
    case Error::kDataAfterEnd:
      return "record after end record";
    case Error::kNoData:
      return "no data";
    case Error::kTooLarge:
      return "image too large";
    case Error::kIo:
      return "cannot read file";
  }
  return "unknown error";
}

int AddressBytes(int type) {
  static constexpr int kBytes[10] = {2, 2, 3, 4, -1, 2, 3, 4, 3, 2};
  return type >= 0 && type <= 9 ? kBytes[type] : -1;
}

int EndTypeFor(int data_type) { return data_type >= 1 && data_type <= 3 ? 10 - data_type : 0; }

int DataTypeFor(int end_type) { return end_type >= 7 && end_type <= 9 ? 10 - end_type : 0; }

uint8_t Checksum(uint32_t address, int addr_bytes, const uint8_t* data, size_t n) {
  unsigned sum = static_cast<unsigned>(addr_bytes) + static_cast<unsigned>(n) + 1u;
  for (int i = 0; i < addr_bytes; i++) sum += (address >> (8 * i)) & 0xFFu;
  for (size_t i = 0; i < n; i++) sum += data[i];
  return static_cast<uint8_t>(~sum & 0xFFu);
}

ParseResult ParseLine(std::string_view line) {
  size_t b = 0;
  size_t e = line.size();
  while (b < e && IsSpace(line[b])) b++;
  while (e > b && IsSpace(line[e - 1])) e--;
  const std::string_view s = line.substr(b, e - b);

  ParseResult res;
  if (s.empty() || s[0] != 'S') {
    res.error = Error::kNoStart;
    res.column = 1;
    res.detail = s.empty() ? "empty line" : "starts with " + Printable(s[0]) + ", not 'S'";
    return res;
  }
  if (s.size() < 2 || s[1] < '0' || s[1] > '9' || s[1] == '4') {
    res.error = Error::kBadType;
    res.column = 2;
    res.detail = s.size() < 2  ? "no type after 'S'"
                 : s[1] == '4' ? "S4 is reserved"
                               : "type " + Printable(s[1]);
    return res;
  }
  const int type = s[1] - '0';
  res.record.type = static_cast<uint8_t>(type);
  for (size_t i = 2; i < s.size(); i++) {
    if (HexValue(s[i]) < 0) {
      res.error = Error::kBadHex;
      res.column = i + 1;
      res.detail = Printable(s[i]) + " at column " + std::to_string(i + 1);
      return res;
    }
  }
  const size_t digits = s.size() - 2;
  if (digits % 2 != 0) {
    res.error = Error::kOddLength;
    res.detail = std::to_string(digits) + " hex digits after the type";
    return res;
  }
  if (digits < 2) {
    res.error = Error::kLengthMismatch;
    res.detail = "no count byte";
    return res;
  }
  std::vector<uint8_t> bytes(digits / 2);
  for (size_t i = 0; i < bytes.size(); i++) {
    bytes[i] = static_cast<uint8_t>(HexValue(s[2 + 2 * i]) << 4 | HexValue(s[3 + 2 * i]));
  }
  if (bytes[0] != bytes.size() - 1) {
    res.error = Error::kLengthMismatch;
    res.detail = "count says " + std::to_string(bytes[0]) + " bytes, the line holds " +
                 std::to_string(bytes.size() - 1);
    return res;
  }
  return Decode(type, bytes);
}

StreamParser::Result StreamParser::Fail(Error e, std::string detail) {
  error_ = e;
  detail_ = std::move(detail);
  state_ = State::kHunt;
  return Result::kError;
}

void StreamParser::Reset() { *this = StreamParser(); }

StreamParser::Result StreamParser::Feed(char c) {
  switch (state_) {
    case State::kHunt:
      if (c == 'S') {
        state_ = State::kType;
      } else {
        skipped_++;
      }
      return Result::kMore;
    case State::kType:
      if (c < '0' || c > '9' || c == '4') {
        return Fail(Error::kBadType, c == '4' ? "S4 is reserved" : "type " + Printable(c));
      }
      record_ = Record{};
      record_.type = static_cast<uint8_t>(c - '0');
      bytes_.clear();
      hi_nibble_ = -1;
      need_ = 1;  // the count byte; then the count says the rest
      state_ = State::kBody;
      return Result::kMore;
    case State::kBody:
      break;
  }
  const int v = HexValue(c);
  if (v < 0) {
    if (c == '\r' || c == '\n') {
      return Fail(Error::kLengthMismatch,
                  "record cut short by a line end after " +
                      std::to_string(bytes_.empty() ? 0 : bytes_.size() - 1) + " of " +
                      (bytes_.empty() ? std::string("?") : std::to_string(bytes_[0])) + " bytes");
    }
    return Fail(Error::kBadHex, Printable(c) + " inside a record");
  }
  if (hi_nibble_ < 0) {
    hi_nibble_ = v;
    return Result::kMore;
  }
  bytes_.push_back(static_cast<uint8_t>(hi_nibble_ << 4 | v));
  hi_nibble_ = -1;
  if (bytes_.size() == 1)
    need_ = bytes_[0];
  else
    need_--;
  if (need_ > 0) return Result::kMore;

  state_ = State::kHunt;
  if (bytes_[0] == 0) {
    return Fail(Error::kCountTooSmall, "count 0");
  }
  ParseResult r = Decode(record_.type, bytes_);
  if (!r.ok()) return Fail(r.error, r.detail);
  record_ = std::move(r.record);
  error_ = Error::kOk;
  detail_.clear();
  return Result::kRecord;
}

std::string FormatRecord(int type, uint32_t address, const uint8_t* data, size_t n) {
  const int ab = AddressBytes(type);
  if (ab < 0) return {};
  if (ab < 4 && address >> (8 * ab) != 0) return {};
  if (n > 255u - static_cast<size_t>(ab) - 1u) return {};
  if (n > 0 && data == nullptr) return {};
  static const char kDigits[] = "0123456789ABCDEF";
  std::string out;
  out.reserve(4 + 2 * (static_cast<size_t>(ab) + n + 1));
  auto put = [&out](unsigned byte) {
    out.push_back(kDigits[(byte >> 4) & 0xF]);
    out.push_back(kDigits[byte & 0xF]);
  };
  out.push_back('S');
  out.push_back(static_cast<char>('0' + type));
  put(static_cast<unsigned>(static_cast<size_t>(ab) + n + 1));
  for (int i = ab - 1; i >= 0; i--) put((address >> (8 * i)) & 0xFFu);
  for (size_t i = 0; i < n; i++) put(data[i]);
  put(Checksum(address, ab, data, n));
  return out;
}

}  // namespace khep::srec
