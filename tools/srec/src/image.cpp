// The memory image and the writer (see khep/srec.hpp).
#include <algorithm>
#include <iterator>

#include "khep/srec.hpp"

namespace khep::srec {

bool Image::Add(uint32_t address, const uint8_t* data, size_t n) {
  if (n == 0) return true;
  const uint64_t end = uint64_t{address} + n;
  if (end > (uint64_t{1} << 32)) return false;
  // First segment that starts after address; its predecessor may touch us.
  auto it = std::upper_bound(segments_.begin(), segments_.end(), address,
                             [](uint32_t a, const Segment& s) { return a < s.address; });
  if (it != segments_.end() && it->address < end) return false;
  if (it != segments_.begin() && std::prev(it)->end() > address) return false;

  if (it != segments_.begin() && std::prev(it)->end() == address) {
    auto prev = std::prev(it);
    prev->bytes.insert(prev->bytes.end(), data, data + n);
    if (it != segments_.end() && it->address == end) {
      prev->bytes.insert(prev->bytes.end(), it->bytes.begin(), it->bytes.end());
      segments_.erase(it);
    }
    return true;
  }
  if (it != segments_.end() && it->address == end) {
    it->bytes.insert(it->bytes.begin(), data, data + n);
    it->address = address;
    return true;
  }
  Segment s;
  s.address = address;
  s.bytes.assign(data, data + n);
  segments_.insert(it, std::move(s));
  return true;
}

size_t Image::size_bytes() const {
  size_t n = 0;
  for (const Segment& s : segments_) n += s.bytes.size();
  return n;
}

uint32_t Image::low() const { return segments_.empty() ? 0 : segments_.front().address; }

uint64_t Image::high_end() const { return segments_.empty() ? 0 : segments_.back().end(); }

std::optional<uint8_t> Image::ByteAt(uint32_t addr) const {
  auto it = std::upper_bound(segments_.begin(), segments_.end(), addr,
                             [](uint32_t a, const Segment& s) { return a < s.address; });
  if (it == segments_.begin()) return std::nullopt;
  --it;
  if (addr >= it->end()) return std::nullopt;
  return it->bytes[addr - it->address];
}

std::vector<std::string> WriteImage(const Image& image, const WriteOptions& options) {
  const int ab = AddressBytes(options.data_type);
  if (options.data_type < 1 || options.data_type > 3) return {};
  if (options.bytes_per_record == 0 ||
      options.bytes_per_record > 255u - static_cast<size_t>(ab) - 1u) {
    return {};
  }
  std::vector<std::string> out;
  if (!image.header.empty()) {
    const auto* h = reinterpret_cast<const uint8_t*>(image.header.data());
    out.push_back(FormatRecord(0, 0, h, std::min<size_t>(image.header.size(), 252)));
  }
  size_t records = 0;
  for (const Segment& s : image.segments()) {
    for (size_t off = 0; off < s.bytes.size(); off += options.bytes_per_record) {
      const size_t n = std::min(options.bytes_per_record, s.bytes.size() - off);
      std::string r = FormatRecord(options.data_type, s.address + static_cast<uint32_t>(off),
                                   s.bytes.data() + off, n);
      if (r.empty()) return {};
      out.push_back(std::move(r));
      records++;
    }
  }
  if (options.count_record) {
    if (records > 0xFFFFu) {
      out.push_back(FormatRecord(6, static_cast<uint32_t>(records), nullptr, 0));
    } else {
      out.push_back(FormatRecord(5, static_cast<uint32_t>(records), nullptr, 0));
    }
    if (out.back().empty()) return {};
  }
  std::string end =
      FormatRecord(EndTypeFor(options.data_type), image.entry.value_or(0), nullptr, 0);
  if (end.empty()) return {};
  out.push_back(std::move(end));
  return out;
}

}  // namespace khep::srec
