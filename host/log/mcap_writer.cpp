#include "khep/log/mcap_writer.hpp"

#include <array>
#include <utility>

namespace khep::log {
namespace {

constexpr uint8_t kMcapMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; i++) {
    uint32_t c = i;
    for (int k = 0; k < 8; k++) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

void PutU8(std::string* b, uint8_t v) { b->push_back(static_cast<char>(v)); }

void PutU16(std::string* b, uint16_t v) {
  for (int i = 0; i < 2; i++) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}

void PutU32(std::string* b, uint32_t v) {
  for (int i = 0; i < 4; i++) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}

void PutU64(std::string* b, uint64_t v) {
  for (int i = 0; i < 8; i++) b->push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}

void PutString(std::string* b, const std::string& s) {
  PutU32(b, static_cast<uint32_t>(s.size()));
  b->append(s);
}

}  // namespace

uint32_t Crc32(uint32_t crc, const uint8_t* data, size_t n) {
  static const std::array<uint32_t, 256> table = MakeCrcTable();
  crc = ~crc;
  for (size_t i = 0; i < n; i++) crc = table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

McapWriter::McapWriter(Sink sink) : sink_(std::move(sink)) {}

bool McapWriter::Put(const uint8_t* data, size_t n) {
  if (failed_) return false;
  if (n == 0) return true;
  if (!sink_(data, n)) {
    failed_ = true;
    return false;
  }
  crc_ = Crc32(crc_, data, n);
  offset_ += n;
  return true;
}

bool McapWriter::Record(McapOp op, const std::string& body) {
  std::string head;
  PutU8(&head, static_cast<uint8_t>(op));
  PutU64(&head, body.size());
  return Put(reinterpret_cast<const uint8_t*>(head.data()), head.size()) &&
         Put(reinterpret_cast<const uint8_t*>(body.data()), body.size());
}

bool McapWriter::Open(const std::string& profile, const std::string& library) {
  if (opened_ || failed_) return false;
  opened_ = true;
  std::string body;
  PutString(&body, profile);
  PutString(&body, library);
  return Put(kMcapMagic, sizeof(kMcapMagic)) && Record(McapOp::kHeader, body);
}

std::string McapWriter::SchemaBody(const Schema& s) {
  std::string b;
  PutU16(&b, s.id);
  PutString(&b, s.name);
  PutString(&b, s.encoding);
  PutString(&b, s.data);  // uint32 length-prefixed bytes
  return b;
}

std::string McapWriter::ChannelBody(const Channel& c) {
  std::string b;
  PutU16(&b, c.id);
  PutU16(&b, c.schema_id);
  PutString(&b, c.topic);
  PutString(&b, c.encoding);
  std::string map;
  for (const auto& kv : c.metadata) {
    PutString(&map, kv.first);
    PutString(&map, kv.second);
  }
  PutString(&b, map);  // Map<string, string>: uint32 byte length, then the pairs
  return b;
}

uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                               const std::string& data) {
  if (!opened_ || closed_ || failed_ || schemas_.size() >= 0xFFFFu) return 0;
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  if (!Record(McapOp::kSchema, SchemaBody(s))) return 0;
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

uint16_t McapWriter::AddChannel(uint16_t schema_id, const std::string& topic,
                                const std::string& message_encoding,
                                const std::vector<std::pair<std::string, std::string>>& metadata) {
  if (!opened_ || closed_ || failed_ || channels_.size() >= 0xFFFFu) return 0;
  if (schema_id > schemas_.size()) return 0;
  Channel c;
  c.id = static_cast<uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.encoding = message_encoding;
  c.metadata = metadata;
  if (!Record(McapOp::kChannel, ChannelBody(c))) return 0;
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

bool McapWriter::Write(uint16_t channel_id, uint64_t log_time_ns, const std::string& data) {
  if (!opened_ || closed_ || failed_) return false;
  if (channel_id == 0 || channel_id > channels_.size()) return false;
  Channel& c = channels_[channel_id - 1];
  std::string head;
  PutU16(&head, channel_id);
  PutU32(&head, static_cast<uint32_t>(c.messages));
  PutU64(&head, log_time_ns);  // log_time
  PutU64(&head, log_time_ns);  // publish_time: the same, none other is known
  std::string op;
  PutU8(&op, static_cast<uint8_t>(McapOp::kMessage));
  PutU64(&op, head.size() + data.size());
  if (!Put(reinterpret_cast<const uint8_t*>(op.data()), op.size()) ||
      !Put(reinterpret_cast<const uint8_t*>(head.data()), head.size()) ||
      !Put(reinterpret_cast<const uint8_t*>(data.data()), data.size())) {
    return false;
  }
  if (message_count_ == 0 || log_time_ns < first_ns_) first_ns_ = log_time_ns;
  if (message_count_ == 0 || log_time_ns > last_ns_) last_ns_ = log_time_ns;
  c.messages++;
  message_count_++;
  return true;
}

bool McapWriter::Close() {
  if (!opened_ || closed_ || failed_) return false;
  closed_ = true;
  std::string data_end;
  PutU32(&data_end, crc_);
  if (!Record(McapOp::kDataEnd, data_end)) return false;

  // The summary: groups by opcode, each remembered for its Summary Offset.
  const uint64_t summary_start = offset_;
  crc_ = 0;
  struct Group {
    McapOp op;
    uint64_t start, length;
  };
  std::vector<Group> groups;
  if (!schemas_.empty()) {
    const uint64_t start = offset_;
    for (const Schema& s : schemas_) {
      if (!Record(McapOp::kSchema, SchemaBody(s))) return false;
    }
    groups.push_back({McapOp::kSchema, start, offset_ - start});
  }
  if (!channels_.empty()) {
    const uint64_t start = offset_;
    for (const Channel& c : channels_) {
      if (!Record(McapOp::kChannel, ChannelBody(c))) return false;
    }
    groups.push_back({McapOp::kChannel, start, offset_ - start});
  }
  std::string stats;
  PutU64(&stats, message_count_);
  PutU16(&stats, static_cast<uint16_t>(schemas_.size()));
  PutU32(&stats, static_cast<uint32_t>(channels_.size()));
  PutU32(&stats, 0);  // attachments
  PutU32(&stats, 0);  // metadata records
  PutU32(&stats, 0);  // chunks
  PutU64(&stats, first_ns_);
  PutU64(&stats, last_ns_);
  std::string counts;
  for (const Channel& c : channels_) {
    PutU16(&counts, c.id);
    PutU64(&counts, c.messages);
  }
  PutString(&stats, counts);  // Map<uint16, uint64>
  {
    const uint64_t start = offset_;
    if (!Record(McapOp::kStatistics, stats)) return false;
    groups.push_back({McapOp::kStatistics, start, offset_ - start});
  }

  const uint64_t summary_offset_start = offset_;
  for (const Group& g : groups) {
    std::string b;
    PutU8(&b, static_cast<uint8_t>(g.op));
    PutU64(&b, g.start);
    PutU64(&b, g.length);
    if (!Record(McapOp::kSummaryOffset, b)) return false;
  }

  // Footer: its CRC covers the summary through its own first two fields.
  std::string head;
  PutU8(&head, static_cast<uint8_t>(McapOp::kFooter));
  PutU64(&head, 8 + 8 + 4);
  PutU64(&head, summary_start);
  PutU64(&head, summary_offset_start);
  if (!Put(reinterpret_cast<const uint8_t*>(head.data()), head.size())) return false;
  std::string crc;
  PutU32(&crc, crc_);
  return Put(reinterpret_cast<const uint8_t*>(crc.data()), crc.size()) &&
         Put(kMcapMagic, sizeof(kMcapMagic));
}

}  // namespace khep::log
