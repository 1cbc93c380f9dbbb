#pragma once
// The run record as MCAP (DIR/run.mcap, see mcap_writer.hpp), beside run.record: the same
// Records, each on the channel of its body, protobuf-encoded with record.proto's schema:
//
//   topic            schema (protobuf)               log time
//   /convoy/header   convoy.record.proto.Header      0
//   /convoy/tick     convoy.record.proto.Tick        the tick's t_s, in ns of sim time
//   /convoy/event    convoy.record.proto.Event       the event's t_s (0 if before the start)
//   /convoy/footer   convoy.record.proto.Footer      the latest log time written
//
// Chunks close (and reach the OS) on every Header, Event and Footer, and on a tick at least
// kFlushPeriod (record_io.hpp) after the last close or when the chunk passes kMcapChunkBytes:
// a killed writer loses the same as run.record's, at most the last second of ticks.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "convoy/record/mcap_writer.hpp"
#include "convoy/record/record_io.hpp"
#include "record/record.pb.h"

namespace convoy::record {

inline constexpr std::uint64_t kMcapChunkBytes = 1u << 20;  // 1 MiB
inline constexpr char kMcapProfile[] = "";                  // no well-known profile fits
inline constexpr char kMcapHeaderTopic[] = "/convoy/header";
inline constexpr char kMcapTickTopic[] = "/convoy/tick";
inline constexpr char kMcapEventTopic[] = "/convoy/event";
inline constexpr char kMcapFooterTopic[] = "/convoy/footer";

// The FileDescriptorSet of record.proto: the "protobuf" schema data of every channel.
std::string RecordDescriptorSet();

// The MCAP twin of a run.record path: the same folder and stem, extension .mcap.
std::filesystem::path McapPathFor(const std::filesystem::path& record_path);

class McapRecordWriter {
 public:
  // Creates the file with its schemas and channels. Throws std::runtime_error naming the path.
  explicit McapRecordWriter(const std::filesystem::path& path);

  // Appends one Record on its body's channel; closes the chunk per the policy above. Throws
  // std::runtime_error naming the path on a write error or a Record with no body.
  void Write(const proto::Record& record);
  // Closes the open chunk (hands it to the OS).
  void Flush() { mcap_.FlushChunk(); }
  // Writes the summary and the footer; closes the file.
  void Close() { mcap_.Close(); }

  const std::filesystem::path& path() const { return mcap_.path(); }
  std::uint64_t messages_written() const { return mcap_.messages_written(); }

 private:
  McapWriter mcap_;
  std::uint16_t channel_[5] = {};   // by proto::Record::BodyCase (1..4)
  std::uint32_t sequence_[5] = {};  // the next sequence number per channel
  std::uint64_t latest_ns_ = 0;
  std::chrono::steady_clock::time_point last_flush_;
  std::string payload_;  // reused serialisation buffer
};

// A run's record in both formats: run.record (record_io.hpp, what `convoy report` reads) and its
// MCAP twin (McapPathFor), written in step. Each operation throws std::runtime_error naming the
// file that failed.
class RunRecordWriter {
 public:
  explicit RunRecordWriter(const std::filesystem::path& record_path)
      : record_(record_path), mcap_(McapPathFor(record_path)) {}

  void Write(const proto::Record& record) {
    record_.Write(record);
    mcap_.Write(record);
  }
  void Flush() {
    record_.Flush();
    mcap_.Flush();
  }
  void Close() {
    record_.Close();
    mcap_.Close();
  }

  const std::filesystem::path& path() const { return record_.path(); }
  const std::filesystem::path& mcap_path() const { return mcap_.path(); }
  std::int64_t entries_written() const { return record_.entries_written(); }

 private:
  RecordWriter record_;
  McapRecordWriter mcap_;
};

}  // namespace convoy::record
