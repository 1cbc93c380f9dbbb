#pragma once
// The run record file (DIR/run.record): crash-safe, append-only, readable up to its last whole
// entry after the writer was killed.
//
// File format (version 1), all integers little-endian:
//
//   offset 0:  magic, the 11 bytes "CONVOYREC1\n"
//   then zero or more entries, each:
//     u32  payload length in bytes (1 .. 64 MiB; 0 and larger values are corrupt)
//     u32  CRC-32 (IEEE, see crc32.hpp) of the payload bytes
//     payload: one serialized convoy.record.proto.Record (record.proto), whose body is set
//
// Entry order (by convention, not enforced by the reader): one Header, then Ticks and Events,
// then one Footer. A file without a Footer comes from a run that did not finish.
//
// The writer flushes its buffer to the OS (write(2) via fflush) on every Header, Event and
// Footer, and on any Write at least kFlushPeriod after the previous flush: a killed process
// loses at most the last second of ticks (provided it kept writing; an idle writer holds what
// it buffered until its next Write, Flush or Close). Data handed to the OS survives the process,
// not a power cut (no fsync). A cut-off tail is told apart from a damaged entry by the reader.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "record/record.pb.h"

namespace convoy::record {

inline constexpr std::string_view kMagic = "CONVOYREC1\n";
inline constexpr std::uint32_t kMaxPayloadBytes = 64u << 20;  // 64 MiB
inline constexpr std::size_t kEntryHeaderBytes = 8;           // length + CRC
inline constexpr std::chrono::milliseconds kFlushPeriod{1000};

// The version of convoy that built this library (the project version), for Header.
const char* ConvoyVersion();

// Appends framed Records to a new file (an existing file is replaced).
class RecordWriter {
 public:
  // Creates the file and writes (and flushes) the magic. Throws std::runtime_error naming the
  // path if it cannot be created or written.
  explicit RecordWriter(const std::filesystem::path& path);
  ~RecordWriter();  // Close(), errors swallowed
  RecordWriter(const RecordWriter&) = delete;
  RecordWriter& operator=(const RecordWriter&) = delete;

  // Appends one entry; flushes per the policy above. Throws std::runtime_error naming the path
  // on a write error, a Record with no body, or a payload above kMaxPayloadBytes.
  void Write(const proto::Record& record);
  // Hands everything buffered to the OS. Throws std::runtime_error naming the path on error.
  void Flush();
  // Flushes and closes; later Writes throw. Throws std::runtime_error naming the path on error.
  void Close();

  const std::filesystem::path& path() const { return path_; }
  std::int64_t entries_written() const { return entries_; }
  std::int64_t bytes_written() const { return bytes_; }  // including the magic

 private:
  std::filesystem::path path_;
  std::unique_ptr<char[]> buffer_;  // the FILE's buffer (glibc ignores a size without one)
  std::FILE* file_ = nullptr;
  std::string payload_;  // reused serialisation buffer
  std::chrono::steady_clock::time_point last_flush_;
  std::int64_t entries_ = 0;
  std::int64_t bytes_ = 0;
};

// Reads the entries of a record file in order. Never throws after construction; never reads
// past the end of the file; a bad entry is reported, not skipped.
class RecordReader {
 public:
  enum class Status {
    kRecord,     // `record` holds the next entry
    kEnd,        // clean end: the file ends exactly after the last entry
    kTruncated,  // the file ends inside an entry (or inside the magic): a cut-off tail
    kCorrupt,    // bad magic, length 0 or > kMaxPayloadBytes, CRC mismatch, unparsable payload,
                 // no body, or a read error
  };

  // Opens the file. Throws std::runtime_error naming the path if it cannot be opened. The magic
  // is checked by the first Next().
  explicit RecordReader(const std::filesystem::path& path);
  ~RecordReader();
  RecordReader(const RecordReader&) = delete;
  RecordReader& operator=(const RecordReader&) = delete;

  // The next entry. After anything but kRecord, every later call returns the same status.
  Status Next(proto::Record& record);

  // For kTruncated / kCorrupt: "PATH: ... at byte offset N: ..."; empty otherwise.
  const std::string& error() const { return error_; }
  // The offset of the entry that Next() reads (or failed to read) next; after kRecord, the
  // offset just past it.
  std::uint64_t offset() const { return offset_; }
  std::uint64_t file_size_bytes() const { return size_bytes_; }
  std::int64_t entries_read() const { return entries_; }

 private:
  Status Fail(Status status, std::uint64_t at, const std::string& what);

  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::uint64_t size_bytes_ = 0;
  std::uint64_t offset_ = 0;
  bool magic_checked_ = false;
  Status final_ = Status::kRecord;  // kRecord while not finished
  std::string error_;
  std::string payload_;
  std::int64_t entries_ = 0;
};

const char* ToString(RecordReader::Status status);

}  // namespace convoy::record
