#include "convoy/record/record_io.hpp"

#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "convoy/record/crc32.hpp"

namespace convoy::record {
namespace {

constexpr std::size_t kWriteBufferBytes = 256 * 1024;

void PutU32(std::uint32_t value, unsigned char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<unsigned char>(value >> (8 * i));
}

std::uint32_t GetU32(const unsigned char* in) {
  std::uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  return value;
}

std::string Errno() { return std::strerror(errno); }

// Printable form of a few bytes, for "bad magic" messages.
std::string Escaped(const unsigned char* data, std::size_t size) {
  std::ostringstream out;
  out << '"';
  for (std::size_t i = 0; i < size; ++i) {
    const unsigned char c = data[i];
    if (c == '\n') {
      out << "\\n";
    } else if (c >= 0x20 && c < 0x7F && c != '"' && c != '\\') {
      out << static_cast<char>(c);
    } else {
      static constexpr char kHex[] = "0123456789abcdef";
      out << "\\x" << kHex[c >> 4] << kHex[c & 0xF];
    }
  }
  out << '"';
  return out.str();
}

std::string Hex32(std::uint32_t value) {
  std::ostringstream out;
  out << "0x" << std::hex << value;
  return out.str();
}

}  // namespace

const char* ConvoyVersion() { return CONVOY_VERSION; }

// --- RecordWriter ---------------------------------------------------------------------------

RecordWriter::RecordWriter(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create record file " + path.string() + ": " + Errno());
  }
  buffer_ = std::make_unique<char[]>(kWriteBufferBytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, kWriteBufferBytes);
  if (std::fwrite(kMagic.data(), 1, kMagic.size(), file_) != kMagic.size()) {
    const std::string error = Errno();
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error("cannot write record file " + path.string() + ": " + error);
  }
  bytes_ = static_cast<std::int64_t>(kMagic.size());
  Flush();
}

RecordWriter::~RecordWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void RecordWriter::Write(const proto::Record& record) {
  if (file_ == nullptr) throw std::runtime_error("record file " + path_.string() + " is closed");
  if (record.body_case() == proto::Record::BODY_NOT_SET) {
    throw std::runtime_error("record file " + path_.string() + ": a Record with no body");
  }
  payload_.clear();
  if (!record.SerializeToString(&payload_)) {
    throw std::runtime_error("record file " + path_.string() + ": cannot serialise a Record");
  }
  if (payload_.size() > kMaxPayloadBytes) {
    throw std::runtime_error("record file " + path_.string() + ": a Record of " +
                             std::to_string(payload_.size()) + " bytes exceeds 64 MiB");
  }
  std::array<unsigned char, kEntryHeaderBytes> head{};
  PutU32(static_cast<std::uint32_t>(payload_.size()), head.data());
  PutU32(Crc32(payload_), head.data() + 4);
  if (std::fwrite(head.data(), 1, head.size(), file_) != head.size() ||
      std::fwrite(payload_.data(), 1, payload_.size(), file_) != payload_.size()) {
    throw std::runtime_error("error writing record file " + path_.string() + ": " + Errno());
  }
  ++entries_;
  bytes_ += static_cast<std::int64_t>(head.size() + payload_.size());
  if (record.body_case() != proto::Record::kTick ||
      std::chrono::steady_clock::now() - last_flush_ >= kFlushPeriod) {
    Flush();
  }
}

void RecordWriter::Flush() {
  if (file_ == nullptr) return;
  if (std::fflush(file_) != 0) {
    throw std::runtime_error("error writing record file " + path_.string() + ": " + Errno());
  }
  last_flush_ = std::chrono::steady_clock::now();
}

void RecordWriter::Close() {
  if (file_ == nullptr) return;
  std::FILE* file = file_;
  file_ = nullptr;
  if (std::fclose(file) != 0) {
    throw std::runtime_error("error closing record file " + path_.string() + ": " + Errno());
  }
}

// --- RecordReader ---------------------------------------------------------------------------

RecordReader::RecordReader(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot open record file " + path.string() + ": " + Errno());
  }
  struct stat info {};
  if (fstat(fileno(file_), &info) != 0 || !S_ISREG(info.st_mode)) {
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error("cannot read record file " + path.string() + ": not a regular file");
  }
  size_bytes_ = static_cast<std::uint64_t>(info.st_size);
}

RecordReader::~RecordReader() {
  if (file_ != nullptr) std::fclose(file_);
}

RecordReader::Status RecordReader::Fail(Status status, std::uint64_t at, const std::string& what) {
  final_ = status;
  error_ = path_.string() + ": " + (status == Status::kTruncated ? "truncated" : "corrupt") +
           " at byte offset " + std::to_string(at) + ": " + what;
  return status;
}

RecordReader::Status RecordReader::Next(proto::Record& record) {
  if (final_ != Status::kRecord) return final_;
  if (!magic_checked_) {
    std::array<unsigned char, kMagic.size()> magic{};
    const std::size_t want = size_bytes_ < magic.size() ? size_bytes_ : magic.size();
    const std::size_t got = std::fread(magic.data(), 1, want, file_);
    if (std::memcmp(magic.data(), kMagic.data(), got) != 0) {
      return Fail(
          Status::kCorrupt, 0,
          "bad magic: expected " +
              Escaped(reinterpret_cast<const unsigned char*>(kMagic.data()), kMagic.size()) +
              ", got " + Escaped(magic.data(), got) + " (not a convoy record file)");
    }
    if (got < magic.size()) {
      return Fail(Status::kTruncated, 0,
                  "the file ends inside the magic (" + std::to_string(got) + " of " +
                      std::to_string(magic.size()) + " bytes)");
    }
    magic_checked_ = true;
    offset_ = magic.size();
  }
  const std::uint64_t remaining = size_bytes_ - offset_;
  if (remaining == 0) {
    final_ = Status::kEnd;
    return final_;
  }
  std::array<unsigned char, kEntryHeaderBytes> head{};
  if (remaining < head.size()) {
    return Fail(Status::kTruncated, offset_,
                "entry header cut short (" + std::to_string(remaining) + " of 8 bytes)");
  }
  if (std::fread(head.data(), 1, head.size(), file_) != head.size()) {
    return Fail(Status::kTruncated, offset_, "entry header unreadable: " + Errno());
  }
  const std::uint32_t length = GetU32(head.data());
  const std::uint32_t stored_crc = GetU32(head.data() + 4);
  if (length == 0) return Fail(Status::kCorrupt, offset_, "entry of length 0");
  if (length > kMaxPayloadBytes) {
    return Fail(Status::kCorrupt, offset_,
                "absurd entry length " + std::to_string(length) + " bytes (limit 64 MiB)");
  }
  const std::uint64_t present = remaining - head.size();
  if (length > present) {
    return Fail(Status::kTruncated, offset_,
                "payload cut short (" + std::to_string(present) + " of " + std::to_string(length) +
                    " bytes)");
  }
  payload_.resize(length);
  if (std::fread(payload_.data(), 1, length, file_) != length) {
    return Fail(Status::kTruncated, offset_, "payload unreadable");
  }
  const std::uint32_t crc = Crc32(payload_);
  if (crc != stored_crc) {
    return Fail(Status::kCorrupt, offset_,
                "CRC mismatch (stored " + Hex32(stored_crc) + ", computed " + Hex32(crc) + ")");
  }
  record.Clear();
  if (!record.ParseFromString(payload_)) {
    return Fail(Status::kCorrupt, offset_, "payload is not a convoy.record.proto.Record");
  }
  if (record.body_case() == proto::Record::BODY_NOT_SET) {
    return Fail(Status::kCorrupt, offset_, "Record with no body");
  }
  offset_ += head.size() + length;
  ++entries_;
  return Status::kRecord;
}

const char* ToString(RecordReader::Status status) {
  switch (status) {
    case RecordReader::Status::kRecord:
      return "record";
    case RecordReader::Status::kEnd:
      return "end";
    case RecordReader::Status::kTruncated:
      return "truncated";
    case RecordReader::Status::kCorrupt:
      return "corrupt";
  }
  return "?";
}

}  // namespace convoy::record
