#pragma once
// An MCAP writer (https://mcap.dev/spec, major version 0): the open container format that
// Foxglove, Lichtblick and rosbag2 read. What it writes:
//
//   <magic><Header><Chunk><Message Index>...<Chunk><Message Index>...<Data End>
//   <Schema>...<Channel>...<Chunk Index>...<Statistics><Summary Offset>...<Footer><magic>
//
// - Chunks are uncompressed (compression ""), each with the CRC-32 of its records; every
//   message in a chunk is indexed by a Message Index record per channel after it.
// - Schema and Channel records go into the chunk that is open when they are added (so that a
//   reader of a cut-off file has them), and again into the summary.
// - The Data End record carries the CRC-32 of every byte before it (from the leading magic on);
//   the Footer the CRC-32 of the summary section through its own summary_offset_start field.
//
// Crash safety: bytes reach the OS (fflush) only when a chunk is closed (FlushChunk, or the
// caller's policy). A killed writer leaves the magic, the Header and every closed chunk with its
// indexes: a streaming reader reads it up to the last closed chunk and then meets a cut-off
// tail; only the messages of the open chunk are lost. Data handed to the OS survives the
// process, not a power cut (no fsync).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace convoy::record {

inline constexpr std::string_view kMcapMagic{"\x89MCAP0\r\n", 8};

class McapWriter {
 public:
  // Creates the file (an existing one is replaced) and writes the magic and the Header record,
  // flushed. Throws std::runtime_error naming the path if it cannot be created or written.
  McapWriter(const std::filesystem::path& path, std::string_view profile, std::string_view library);
  ~McapWriter();  // Close(), errors swallowed
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // A schema (encoding e.g. "protobuf", data its FileDescriptorSet); returns its id (1, 2, ...).
  std::uint16_t AddSchema(std::string_view name, std::string_view encoding, std::string_view data);
  // A channel on `topic` with messages in `message_encoding`; returns its id (0, 1, ...).
  std::uint16_t AddChannel(std::uint16_t schema_id, std::string_view topic,
                           std::string_view message_encoding,
                           const std::map<std::string, std::string>& metadata = {});

  // Appends a message to the open chunk (publish time = log time). Throws std::runtime_error on
  // an unknown channel or after Close().
  void WriteMessage(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time_ns,
                    std::string_view data);

  // Writes the open chunk (if it holds anything) and its message indexes, and hands the file's
  // bytes to the OS. Throws std::runtime_error naming the path on a write error.
  void FlushChunk();
  // FlushChunk, the Data End record, the summary, the Footer and the closing magic; closes the
  // file. Later calls do nothing. Throws std::runtime_error naming the path on error.
  void Close();

  const std::filesystem::path& path() const { return path_; }
  std::uint64_t open_chunk_bytes() const { return chunk_records_.size(); }
  std::uint64_t messages_written() const { return message_count_; }
  std::uint32_t chunks_written() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time_ns, end_time_ns, offset, length, message_index_length;
    std::uint64_t records_size;
    std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  };

  void Append(std::string_view bytes);  // to the file, counted in the data-section CRC
  void Check(bool ok, const char* what) const;

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::uint64_t file_offset_ = 0;
  std::uint32_t data_crc_ = 0;

  std::vector<std::string> schema_records_;   // content of each Schema record, by id - 1
  std::vector<std::string> channel_records_;  // content of each Channel record, by id
  std::string chunk_records_;                 // the open chunk's records
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  bool chunk_has_messages_ = false;
  std::vector<ChunkIndex> chunk_indexes_;

  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ns_ = 0, end_time_ns_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts_;
};

}  // namespace convoy::record
