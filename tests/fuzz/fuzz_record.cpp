// Fuzzes the run-record reader: any bytes as a run.record file -> convoy::record::RecordReader
// (the magic, the [length][CRC-32][payload] framing, the protobuf parse of every entry), then
// the record conversions of convoy/convert/record.hpp on what it yields (RobotTick, Role,
// StepStatus) and the event kinds (domain::EventKindFromString).
//
// Every input is read twice: as it is, and with the CRC of every whole entry recomputed, so
// that mutated payloads get past the CRC to the protobuf parser and the conversions. The file
// is a memfd, opened by the reader through /proc/self/fd: nothing is left on disk, not even
// after a crash.
//
// A failure is: a crash, a sanitizer report (ASan, UBSan), a leak, a timeout, an exception out
// of the reader (Next() never throws) or the conversions, or a broken promise of record_io.hpp
// (reading past the end of the file, a status that changes after the end, an error() that does
// not go with the status) or of the conversions (an accepted RobotTick converts back to itself,
// a known event kind is its own text).
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include <google/protobuf/stubs/logging.h>

#include "convoy/convert/record.hpp"
#include "convoy/domain/enums.hpp"
#include "convoy/record/crc32.hpp"
#include "convoy/record/record_io.hpp"
#include "fuzz_check.hpp"

namespace {

namespace pb = convoy::record::proto;
using convoy::record::RecordReader;
using Status = RecordReader::Status;

// One memfd for the whole process, rewritten for every input.
class MemoryFile {
 public:
  MemoryFile() : fd_(memfd_create("fuzz_record", 0)) {
    if (fd_ < 0) Die("memfd_create");
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }

  void Write(std::string_view bytes) {
    if (ftruncate(fd_, 0) != 0) Die("ftruncate");
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t wrote =
          pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
      if (wrote < 0 && errno == EINTR) continue;
      if (wrote <= 0) Die("pwrite");
      done += static_cast<std::size_t>(wrote);
    }
  }

  const std::string& path() const { return path_; }

 private:
  [[noreturn]] static void Die(const char* what) {
    std::fprintf(stderr, "fuzz_record: %s: %s\n", what, std::strerror(errno));
    std::abort();
  }

  int fd_;
  std::string path_;
};

std::uint32_t GetU32(const char* in) {
  std::uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= std::uint32_t{static_cast<unsigned char>(in[i])} << (8 * i);
  return value;
}

void PutU32(std::uint32_t value, char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<char>(value >> (8 * i));
}

// `bytes` with the CRC of every whole entry (after the magic, in file order) recomputed; stops
// at the first entry whose length the reader refuses or that is cut off.
std::string WithEntryCrcsRepaired(std::string_view bytes) {
  std::string repaired(bytes);
  std::size_t at = convoy::record::kMagic.size();
  while (at <= repaired.size() && repaired.size() - at >= convoy::record::kEntryHeaderBytes) {
    const std::uint32_t length = GetU32(repaired.data() + at);
    const std::size_t payload_at = at + convoy::record::kEntryHeaderBytes;
    if (length == 0 || length > convoy::record::kMaxPayloadBytes ||
        length > repaired.size() - payload_at) {
      break;
    }
    const std::string_view payload(repaired.data() + payload_at, length);
    PutU32(convoy::record::Crc32(payload), repaired.data() + at + 4);
    at = payload_at + length;
  }
  return repaired;
}

void ConvertRobotTick(const pb::RobotTick& robot_tick, double t_s) {
  const std::optional<convoy::domain::RobotTick> tick = convoy::convert::FromProto(robot_tick, t_s);
  if (!tick) return;  // an unknown role or step status: refused, as documented
  pb::RobotTick back;
  convoy::convert::ToProto(*tick, &back);
  pb::RobotTick known = robot_tick;
  known.DiscardUnknownFields();
  CONVOY_FUZZ_CHECK(back.SerializeAsString() == known.SerializeAsString(),
                    "an accepted RobotTick converts back to itself");
}

void ConvertRecord(const pb::Record& record) {
  switch (record.body_case()) {
    case pb::Record::kHeader:
      for (const pb::RobotInfo& robot : record.header().robots()) {
        convoy::convert::FromProto(robot.role());
      }
      break;
    case pb::Record::kTick:
      for (const pb::RobotTick& robot_tick : record.tick().robots()) {
        ConvertRobotTick(robot_tick, record.tick().t_s());
      }
      break;
    case pb::Record::kEvent: {
      const std::string& kind = record.event().kind();
      if (const auto event_kind = convoy::domain::EventKindFromString(kind)) {
        CONVOY_FUZZ_CHECK(kind == convoy::domain::ToString(*event_kind),
                          "a known event kind is its own text");
      }
      break;
    }
    case pb::Record::kFooter:
    case pb::Record::BODY_NOT_SET:
      break;
  }
}

void ReadRecordFile(MemoryFile& file, std::string_view bytes) {
  file.Write(bytes);
  RecordReader reader(file.path());
  CONVOY_FUZZ_CHECK(reader.file_size_bytes() == bytes.size(), "the reader sees the whole file");
  pb::Record record;
  std::int64_t records = 0;
  Status status;
  while ((status = reader.Next(record)) == Status::kRecord) {
    ++records;
    CONVOY_FUZZ_CHECK(record.body_case() != pb::Record::BODY_NOT_SET, "a record has a body");
    CONVOY_FUZZ_CHECK(reader.offset() <= bytes.size(), "never reads past the end of the file");
    CONVOY_FUZZ_CHECK(reader.entries_read() == records, "entries_read counts the records");
    // Every entry takes at least its 8-byte header and a 1-byte payload.
    CONVOY_FUZZ_CHECK(records <= static_cast<std::int64_t>(bytes.size() / 9), "no endless read");
    CONVOY_FUZZ_CHECK(reader.error().empty(), "no error while records come");
    ConvertRecord(record);
  }
  CONVOY_FUZZ_CHECK(reader.offset() <= bytes.size(), "never reads past the end of the file");
  if (status == Status::kEnd) {
    CONVOY_FUZZ_CHECK(reader.offset() == bytes.size(), "a clean end is the end of the file");
    CONVOY_FUZZ_CHECK(reader.error().empty(), "a clean end has no error");
  } else {
    CONVOY_FUZZ_CHECK(status == Status::kTruncated || status == Status::kCorrupt,
                      "Next() returns one of its four statuses");
    CONVOY_FUZZ_CHECK(reader.error().rfind(file.path() + ": ", 0) == 0,
                      "a truncated or corrupt file's error() names its path");
  }
  const std::string error = reader.error();
  const std::uint64_t offset = reader.offset();
  for (int again = 0; again < 2; ++again) {
    CONVOY_FUZZ_CHECK(reader.Next(record) == status, "after the end, Next() says the same");
    CONVOY_FUZZ_CHECK(reader.error() == error && reader.offset() == offset,
                      "after the end, the error and the offset stay");
  }
  CONVOY_FUZZ_CHECK(reader.entries_read() == records, "entries_read counts the records");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  // A mutated payload makes protobuf log (e.g. invalid UTF-8 in a string field) before the
  // parse fails; the reader reports that as kCorrupt, which is all that matters here.
  google::protobuf::SetLogHandler(nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static MemoryFile file;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  ReadRecordFile(file, bytes);
  const std::string repaired = WithEntryCrcsRepaired(bytes);
  if (repaired != bytes) ReadRecordFile(file, repaired);
  return 0;
}
