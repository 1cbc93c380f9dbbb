#include "convoy/record/mcap_record.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <cmath>
#include <stdexcept>

#include "convoy/record/record_io.hpp"

namespace convoy::record {
namespace {

std::uint64_t SimTimeNs(double t_s) {
  if (!std::isfinite(t_s) || t_s <= 0.0) return 0;
  return static_cast<std::uint64_t>(std::llround(t_s * 1e9));
}

}  // namespace

std::string RecordDescriptorSet() {
  google::protobuf::FileDescriptorSet set;
  proto::Record::descriptor()->file()->CopyTo(set.add_file());
  return set.SerializeAsString();
}

std::filesystem::path McapPathFor(const std::filesystem::path& record_path) {
  std::filesystem::path path = record_path;
  return path.replace_extension(".mcap");
}

McapRecordWriter::McapRecordWriter(const std::filesystem::path& path)
    : mcap_(path, kMcapProfile, std::string("convoy ") + ConvoyVersion()),
      last_flush_(std::chrono::steady_clock::now()) {
  const std::string descriptors = RecordDescriptorSet();
  const auto add = [&](proto::Record::BodyCase body, const google::protobuf::Descriptor* type,
                       const char* topic) {
    const std::uint16_t schema = mcap_.AddSchema(type->full_name(), "protobuf", descriptors);
    channel_[body] = mcap_.AddChannel(schema, topic, "protobuf");
  };
  add(proto::Record::kHeader, proto::Header::descriptor(), kMcapHeaderTopic);
  add(proto::Record::kTick, proto::Tick::descriptor(), kMcapTickTopic);
  add(proto::Record::kEvent, proto::Event::descriptor(), kMcapEventTopic);
  add(proto::Record::kFooter, proto::Footer::descriptor(), kMcapFooterTopic);
  mcap_.FlushChunk();  // the schemas and channels are on disk before any message
}

void McapRecordWriter::Write(const proto::Record& record) {
  std::uint64_t log_time_ns = 0;
  bool close_chunk = true;
  payload_.clear();
  switch (record.body_case()) {
    case proto::Record::kHeader:
      record.header().AppendToString(&payload_);
      break;
    case proto::Record::kTick:
      log_time_ns = SimTimeNs(record.tick().t_s());
      record.tick().AppendToString(&payload_);
      close_chunk = false;
      break;
    case proto::Record::kEvent:
      log_time_ns = SimTimeNs(record.event().t_s());
      record.event().AppendToString(&payload_);
      break;
    case proto::Record::kFooter:
      log_time_ns = latest_ns_;
      record.footer().AppendToString(&payload_);
      break;
    case proto::Record::BODY_NOT_SET:
      throw std::runtime_error(path().string() + ": a Record with no body");
  }
  if (log_time_ns > latest_ns_) latest_ns_ = log_time_ns;
  const int body = record.body_case();
  mcap_.WriteMessage(channel_[body], sequence_[body]++, log_time_ns, payload_);
  const auto now = std::chrono::steady_clock::now();
  if (close_chunk || now - last_flush_ >= kFlushPeriod ||
      mcap_.open_chunk_bytes() >= kMcapChunkBytes) {
    mcap_.FlushChunk();
    last_flush_ = now;
  }
}

}  // namespace convoy::record
