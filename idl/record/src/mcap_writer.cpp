#include "convoy/record/mcap_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "convoy/record/crc32.hpp"

namespace convoy::record {
namespace {

// Record opcodes (spec, "Records").
enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian serialisation of the spec's types ("Serialization").
template <typename Unsigned>
void PutLittleEndian(std::string& out, Unsigned value) {
  char bytes[sizeof(Unsigned)];
  for (std::size_t i = 0; i < sizeof(Unsigned); ++i) {
    bytes[i] = static_cast<char>(static_cast<std::uint8_t>(value >> (8 * i)));
  }
  out.append(bytes, sizeof bytes);
}
void PutU8(std::string& out, std::uint8_t value) { out.push_back(static_cast<char>(value)); }
void PutU16(std::string& out, std::uint16_t value) { PutLittleEndian(out, value); }
void PutU32(std::string& out, std::uint32_t value) { PutLittleEndian(out, value); }
void PutU64(std::string& out, std::uint64_t value) { PutLittleEndian(out, value); }
void PutString(std::string& out, std::string_view text) {  // also uint32-prefixed Bytes
  PutU32(out, static_cast<std::uint32_t>(text.size()));
  out.append(text);
}
// <opcode><uint64 content length><content>
std::string Framed(std::uint8_t opcode, std::string_view content) {
  std::string record;
  record.reserve(9 + content.size());
  PutU8(record, opcode);
  PutU64(record, content.size());
  record.append(content);
  return record;
}

}  // namespace

McapWriter::McapWriter(const std::filesystem::path& path, std::string_view profile,
                       std::string_view library)
    : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create " + path.string() + ": " + std::strerror(errno));
  }
  Append(kMcapMagic);
  std::string header;
  PutString(header, profile);
  PutString(header, library);
  Append(Framed(kHeader, header));
  Check(std::fflush(file_) == 0, "write");
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (const std::exception&) {  // a destructor does not throw; Close() reports to callers
  }
  if (file_ != nullptr) std::fclose(file_);
}

void McapWriter::Check(bool ok, const char* what) const {
  if (!ok)
    throw std::runtime_error("cannot " + std::string(what) + " " + path_.string() + ": " +
                             std::strerror(errno));
}

void McapWriter::Append(std::string_view bytes) {
  Check(file_ != nullptr, "write (closed)");
  Check(std::fwrite(bytes.data(), 1, bytes.size(), file_) == bytes.size(), "write");
  data_crc_ = Crc32(bytes, data_crc_);
  file_offset_ += bytes.size();
}

std::uint16_t McapWriter::AddSchema(std::string_view name, std::string_view encoding,
                                    std::string_view data) {
  const auto id = static_cast<std::uint16_t>(schema_records_.size() + 1);
  std::string content;
  PutU16(content, id);
  PutString(content, name);
  PutString(content, encoding);
  PutString(content, data);
  chunk_records_ += Framed(kSchema, content);
  schema_records_.push_back(std::move(content));
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, std::string_view topic,
                                     std::string_view message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  const auto id = static_cast<std::uint16_t>(channel_records_.size());
  std::string content;
  PutU16(content, id);
  PutU16(content, schema_id);
  PutString(content, topic);
  PutString(content, message_encoding);
  std::string entries;
  for (const auto& [key, value] : metadata) {
    PutString(entries, key);
    PutString(entries, value);
  }
  PutString(content, entries);
  chunk_records_ += Framed(kChannel, content);
  channel_records_.push_back(std::move(content));
  return id;
}

void McapWriter::WriteMessage(std::uint16_t channel_id, std::uint32_t sequence,
                              std::uint64_t log_time_ns, std::string_view data) {
  Check(file_ != nullptr, "write a message to (closed)");
  if (channel_id >= channel_records_.size()) {
    throw std::runtime_error(path_.string() + ": message on unknown channel " +
                             std::to_string(channel_id));
  }
  // Framed(kMessage, content), written in place: no copies of the message on the way.
  constexpr std::uint64_t kMessageFields = 2 + 4 + 8 + 8;
  chunk_index_[channel_id].emplace_back(log_time_ns, chunk_records_.size());
  PutU8(chunk_records_, kMessage);
  PutU64(chunk_records_, kMessageFields + data.size());
  PutU16(chunk_records_, channel_id);
  PutU32(chunk_records_, sequence);
  PutU64(chunk_records_, log_time_ns);  // log_time
  PutU64(chunk_records_, log_time_ns);  // publish_time
  chunk_records_.append(data);
  if (!chunk_has_messages_ || log_time_ns < chunk_start_ns_) chunk_start_ns_ = log_time_ns;
  if (!chunk_has_messages_ || log_time_ns > chunk_end_ns_) chunk_end_ns_ = log_time_ns;
  if (message_count_ == 0 || log_time_ns < start_time_ns_) start_time_ns_ = log_time_ns;
  if (message_count_ == 0 || log_time_ns > end_time_ns_) end_time_ns_ = log_time_ns;
  chunk_has_messages_ = true;
  ++message_count_;
  ++channel_message_counts_[channel_id];
}

void McapWriter::FlushChunk() {
  if (file_ == nullptr || chunk_records_.empty()) return;
  ChunkIndex index{};
  index.start_time_ns = chunk_has_messages_ ? chunk_start_ns_ : 0;
  index.end_time_ns = chunk_has_messages_ ? chunk_end_ns_ : 0;
  index.records_size = chunk_records_.size();
  // Framed(kChunk, fields + records), written as its head and the records (not copied into
  // one string first).
  std::string fields;
  PutU64(fields, index.start_time_ns);
  PutU64(fields, index.end_time_ns);
  PutU64(fields, chunk_records_.size());  // uncompressed_size
  PutU32(fields, Crc32(chunk_records_));  // uncompressed_crc
  PutString(fields, "");                  // compression: none
  PutU64(fields, chunk_records_.size());
  std::string head;
  PutU8(head, kChunk);
  PutU64(head, fields.size() + chunk_records_.size());
  head.append(fields);
  index.offset = file_offset_;
  index.length = head.size() + chunk_records_.size();
  Append(head);
  Append(chunk_records_);
  const std::uint64_t indexes_start = file_offset_;
  for (const auto& [channel_id, entries] : chunk_index_) {
    std::string content;
    PutU16(content, channel_id);
    PutU32(content, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [log_time_ns, offset] : entries) {
      PutU64(content, log_time_ns);
      PutU64(content, offset);
    }
    index.message_index_offsets[channel_id] = file_offset_;
    Append(Framed(kMessageIndex, content));
  }
  index.message_index_length = file_offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_records_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  Check(std::fflush(file_) == 0, "write");
}

void McapWriter::Close() {
  if (file_ == nullptr) return;
  FlushChunk();
  std::string data_end;
  PutU32(data_end, data_crc_);
  Append(Framed(kDataEnd, data_end));

  // The summary, grouped by opcode, each group located by a Summary Offset record.
  const std::uint64_t summary_start = file_offset_;
  std::string summary;
  std::vector<std::string> offsets;
  const auto group = [&](std::uint8_t opcode, const std::string& records) {
    if (records.empty()) return;
    std::string offset;
    PutU8(offset, opcode);
    PutU64(offset, summary_start + summary.size());
    PutU64(offset, records.size());
    offsets.push_back(Framed(kSummaryOffset, offset));
    summary += records;
  };
  std::string schemas, channels, chunk_indexes, statistics;
  for (const std::string& schema : schema_records_) schemas += Framed(kSchema, schema);
  for (const std::string& channel : channel_records_) channels += Framed(kChannel, channel);
  for (const ChunkIndex& index : chunk_indexes_) {
    std::string content;
    PutU64(content, index.start_time_ns);
    PutU64(content, index.end_time_ns);
    PutU64(content, index.offset);
    PutU64(content, index.length);
    std::string offsets_map;
    for (const auto& [channel_id, offset] : index.message_index_offsets) {
      PutU16(offsets_map, channel_id);
      PutU64(offsets_map, offset);
    }
    PutString(content, offsets_map);
    PutU64(content, index.message_index_length);
    PutString(content, "");               // compression
    PutU64(content, index.records_size);  // compressed_size
    PutU64(content, index.records_size);  // uncompressed_size
    chunk_indexes += Framed(kChunkIndex, content);
  }
  {
    std::string content;
    PutU64(content, message_count_);
    PutU16(content, static_cast<std::uint16_t>(schema_records_.size()));
    PutU32(content, static_cast<std::uint32_t>(channel_records_.size()));
    PutU32(content, 0);  // attachments
    PutU32(content, 0);  // metadata
    PutU32(content, static_cast<std::uint32_t>(chunk_indexes_.size()));
    PutU64(content, message_count_ > 0 ? start_time_ns_ : 0);
    PutU64(content, message_count_ > 0 ? end_time_ns_ : 0);
    std::string counts;
    for (const auto& [channel_id, count] : channel_message_counts_) {
      PutU16(counts, channel_id);
      PutU64(counts, count);
    }
    PutString(content, counts);
    statistics = Framed(kStatistics, content);
  }
  group(kSchema, schemas);
  group(kChannel, channels);
  group(kChunkIndex, chunk_indexes);
  group(kStatistics, statistics);
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const std::string& offset : offsets) summary += offset;

  // Footer: summary_start, summary_offset_start, then the CRC of the summary section through
  // summary_offset_start (the footer's opcode and length included).
  std::string footer_head;
  PutU8(footer_head, kFooter);
  PutU64(footer_head, 8 + 8 + 4);
  PutU64(footer_head, summary.empty() ? 0 : summary_start);
  PutU64(footer_head, offsets.empty() ? 0 : summary_offset_start);
  std::string tail = summary + footer_head;
  PutU32(tail, Crc32(tail));
  tail.append(kMcapMagic);
  Append(tail);
  std::FILE* file = file_;
  file_ = nullptr;
  errno = 0;
  if (std::fclose(file) != 0) {
    throw std::runtime_error("cannot write " + path_.string() + ": " + std::strerror(errno));
  }
}

}  // namespace convoy::record
