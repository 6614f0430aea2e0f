// An MCAP writer (MCAP format version 0, https://mcap.dev/spec), written
// from the specification: no MCAP library is packaged for Debian.
//
// The file it writes, in order:
//   magic, Header,
//   data section: Schema and Channel records as they are added, Message
//     records as they are written (unchunked: every record straight out, so
//     memory stays bounded whatever the length of the run), DataEnd with the
//     CRC-32 of every byte before it (from the leading magic on);
//   summary section, grouped by opcode: a copy of every Schema, of every
//     Channel, one Statistics (message, schema and channel counts, first and
//     last log time, messages per channel);
//   summary offset section: one Summary Offset per group above;
//   Footer (summary_start, summary_offset_start, and the CRC-32 of every
//   byte from the summary's first record through summary_offset_start),
//   magic.
// Integers are little-endian, built with shifts; strings and maps carry a
// uint32 byte length; times are uint64 nanoseconds (the caller's epoch: khep
// uses mission time). CRC-32 is the IEEE one of zlib and PNG (reflected
// polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF).
//
// Bytes go to a sink the caller gives (a file, a buffer). The first failed
// sink call fails the writer for good: every later call returns false and
// writes nothing, and Close() does not write the summary.
#ifndef KHEP_HOST_LOG_MCAP_WRITER_HPP_
#define KHEP_HOST_LOG_MCAP_WRITER_HPP_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace khep::log {

// CRC-32 (IEEE) of n bytes, continuing from crc (0 to start).
uint32_t Crc32(uint32_t crc, const uint8_t* data, size_t n);

// The MCAP record opcodes this writer uses.
enum class McapOp : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

class McapWriter {
 public:
  // Receives the file's bytes in order; returns false on a failed write.
  using Sink = std::function<bool(const uint8_t* data, size_t n)>;

  explicit McapWriter(Sink sink);

  // Magic and Header. profile: "" (no well-known profile) or e.g. "x-khep";
  // library: the writer's name and version, free text. Call once, first.
  bool Open(const std::string& profile, const std::string& library);

  // A schema, written at once to the data section; returns its id (1, 2,
  // ...), or 0 when the writer has failed. encoding: "jsonschema" for JSON
  // messages; data: the schema text.
  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  // A channel on schema_id (0: no schema); returns its id (1, 2, ...), or
  // 0 when the writer has failed. message_encoding: "json" here.
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic,
                      const std::string& message_encoding,
                      const std::vector<std::pair<std::string, std::string>>& metadata = {});

  // One message on channel_id (an id AddChannel returned). log_time_ns is
  // also the publish time; the sequence number is the channel's count so far.
  bool Write(uint16_t channel_id, uint64_t log_time_ns, const std::string& data);

  // DataEnd, the summary, its offsets, Footer and magic. False when the
  // writer has failed (now or before); then the file is not a whole MCAP.
  bool Close();

  bool failed() const { return failed_; }
  uint64_t bytes() const { return offset_; }
  uint64_t messages() const { return message_count_; }

 private:
  struct Schema {
    uint16_t id;
    std::string name, encoding, data;
  };
  struct Channel {
    uint16_t id, schema_id;
    std::string topic, encoding;
    std::vector<std::pair<std::string, std::string>> metadata;
    uint64_t messages = 0;
  };

  // Appends the record (opcode, uint64 length, body) to the file.
  bool Record(McapOp op, const std::string& body);
  bool Put(const uint8_t* data, size_t n);
  static std::string SchemaBody(const Schema& s);
  static std::string ChannelBody(const Channel& c);

  Sink sink_;
  bool failed_ = false;
  bool opened_ = false;
  bool closed_ = false;
  uint64_t offset_ = 0;  // bytes written so far
  uint32_t crc_ = 0;     // CRC-32 of every byte so far (the data section's, until DataEnd)
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  uint64_t message_count_ = 0;
  uint64_t first_ns_ = 0, last_ns_ = 0;
};

}  // namespace khep::log

#endif  // KHEP_HOST_LOG_MCAP_WRITER_HPP_
