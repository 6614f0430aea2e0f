// The file validator (see khep/srec.hpp).
#include <cstdio>
#include <fstream>
#include <sstream>

#include "khep/srec.hpp"

namespace khep::srec {
namespace {

std::string Hex(uint64_t v, int digits = 6) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%0*llX", digits, static_cast<unsigned long long>(v));
  return buf;
}

std::string RangeText(const AddressRange& r) { return Hex(r.begin) + ".." + Hex(r.end - 1); }

std::string Trim(std::string_view s) {
  size_t b = 0;
  size_t e = s.size();
  auto space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
  };
  while (b < e && space(s[b])) b++;
  while (e > b && space(s[e - 1])) e--;
  return std::string(s.substr(b, e - b));
}

}  // namespace

std::string ToString(const Issue& issue) {
  std::string out = issue.line == 0 ? std::string("file") : "line " + std::to_string(issue.line);
  out += ": ";
  out += ErrorName(issue.error);
  if (!issue.message.empty()) {
    out += ": ";
    out += issue.message;
  }
  return out;
}

FileReport Validate(std::string_view text, const ValidateOptions& options) {
  FileReport rep;
  const size_t max_bytes =
      options.max_bytes ? options.max_bytes : static_cast<size_t>(options.range.size());
  auto error = [&rep, &options](size_t line, Error e, std::string msg) {
    if (rep.errors.size() < options.max_errors) {
      rep.errors.push_back(Issue{line, e, std::move(msg)});
    } else {
      rep.errors_truncated = true;
    }
  };
  auto warn = [&rep](size_t line, Error e, std::string msg) {
    rep.warnings.push_back(Issue{line, e, std::move(msg)});
  };

  size_t end_line = 0;
  int end_type = 0;
  unsigned data_types = 0;  // bit t set: an S<t> data record was seen
  size_t header_line = 0;
  size_t data_seen = 0;  // data records in the file, valid or not (for S5)

  size_t pos = 0;
  size_t line_no = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    const std::string_view raw = text.substr(pos, nl - pos);
    pos = nl + 1;
    line_no++;
    std::string t = Trim(raw);
    if (t.empty()) continue;

    ParseResult pr = ParseLine(t);
    if (!pr.ok()) {
      if (pr.record.is_data() && end_line == 0) data_seen++;
      error(line_no, pr.error, pr.detail);
      continue;
    }
    const Record& r = pr.record;
    if (end_line != 0) {
      if (r.is_end()) {
        error(line_no, Error::kDuplicateEnd,
              "S" + std::to_string(r.type) + " after the end record on line " +
                  std::to_string(end_line));
      } else {
        error(line_no, Error::kDataAfterEnd,
              "S" + std::to_string(r.type) + " after the end record on line " +
                  std::to_string(end_line));
      }
      continue;
    }

    bool good = true;
    if (r.is_header()) {
      if (header_line != 0) {
        warn(line_no, Error::kOk,
             "second S0 header (first on line " + std::to_string(header_line) + ")");
      } else {
        header_line = line_no;
        for (uint8_t b : r.data) {
          if (b == 0) break;
          rep.image.header.push_back(static_cast<char>(b));
        }
      }
    } else if (r.is_data()) {
      data_types |= 1u << r.type;
      data_seen++;
      const size_t n = r.data.size();
      if (!options.range.Contains(r.address, n)) {
        error(line_no, Error::kAddressRange,
              Hex(r.address) + ".." + Hex(uint64_t{r.address} + (n ? n - 1 : 0)) + " is outside " +
                  RangeText(options.range));
        good = false;
      } else if (!rep.image.Add(r.address, r.data)) {
        error(line_no, Error::kOverlap,
              Hex(r.address) + ".." + Hex(uint64_t{r.address} + n - 1) +
                  " overlaps bytes loaded by an earlier record");
        good = false;
      } else {
        rep.data_records++;
      }
    } else if (r.is_count()) {
      if (!r.data.empty()) {
        error(line_no, Error::kEndWithData,
              "S" + std::to_string(r.type) + " with " + std::to_string(r.data.size()) +
                  " data bytes");
        good = false;
      } else if (r.address != data_seen) {
        error(line_no, Error::kCountMismatch,
              "S" + std::to_string(r.type) + " says " + std::to_string(r.address) +
                  " data records, " + std::to_string(data_seen) + " came before it");
        good = false;
      }
    } else {  // end record
      end_line = line_no;
      end_type = r.type;
      if (!r.data.empty()) {
        error(line_no, Error::kEndWithData,
              "S" + std::to_string(r.type) + " with " + std::to_string(r.data.size()) +
                  " data bytes");
        good = false;
      }
      if (!options.range.Contains(r.address, 1)) {
        error(line_no, Error::kEntryRange,
              "entry " + Hex(r.address) + " is outside " + RangeText(options.range));
        good = false;
      }
      rep.image.entry = r.address;
    }
    if (good) {
      rep.download_bytes += t.size() + 1;
      rep.records.push_back(FileRecord{line_no, std::move(t), pr.record});
    }
  }
  rep.lines = line_no;

  if (rep.errors_truncated) return rep;
  if (end_line == 0) {
    error(0, Error::kMissingEnd,
          "no S7/S8/S9 end record in " + std::to_string(rep.lines) + " lines");
  }
  if (rep.data_records == 0 && data_types == 0) {
    error(0, Error::kNoData, "no S1/S2/S3 data record");
  }
  if (rep.image.size_bytes() > max_bytes) {
    error(
        0, Error::kTooLarge,
        std::to_string(rep.image.size_bytes()) + " data bytes, limit " + std::to_string(max_bytes));
  }

  if (header_line == 0) warn(0, Error::kOk, "no S0 header record");
  if ((data_types & (data_types - 1)) != 0) {
    warn(0, Error::kOk, "data record types mixed (S1/S2/S3)");
  }
  if (end_type != 0 && data_types != 0 && (data_types & (1u << DataTypeFor(end_type))) == 0) {
    warn(end_line, Error::kOk,
         "end record S" + std::to_string(end_type) + " does not match the data records' type");
  }
  if (rep.image.entry && !rep.image.empty() && !rep.image.ByteAt(*rep.image.entry)) {
    warn(end_line, Error::kOk, "entry " + Hex(*rep.image.entry) + " is not a loaded byte");
  }
  return rep;
}

FileReport ValidateFile(const std::string& path, const ValidateOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    FileReport rep;
    rep.errors.push_back(Issue{0, Error::kIo, path});
    return rep;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    FileReport rep;
    rep.errors.push_back(Issue{0, Error::kIo, path + ": read error"});
    return rep;
  }
  return Validate(ss.str(), options);
}

}  // namespace khep::srec
