// The run record file: CRC-32 vectors, framing round trip, a cut at every byte of the tail,
// every byte of one payload flipped, bad magic, absurd lengths, and a SIGKILLed writer.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "convoy/record/crc32.hpp"
#include "convoy/record/record_io.hpp"

namespace convoy::record {
namespace {

namespace fs = std::filesystem;
using google::protobuf::util::MessageDifferencer;
using Status = RecordReader::Status;

fs::path TempPath(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_record_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

proto::Record MakeHeader() {
  proto::Record r;
  proto::Header* h = r.mutable_header();
  h->set_scenario_name("unit");
  h->set_scenario_path("/tmp/unit.pbtxt");
  h->set_scenario_text("name: \"unit\"\nstep_s: 0.01\n");
  h->set_controller("adrc");
  h->set_plant("model");
  h->set_mode("sim");
  h->set_convoy_version(ConvoyVersion());
  h->set_start_unix_ns(1'765'000'000'123'456'789);
  h->set_step_s(0.01);
  h->set_duration_s(1.0);
  for (int id = 1; id <= 2; ++id) {
    proto::RobotInfo* info = h->add_robots();
    info->set_id(id);
    info->set_leader_id(id - 1);
    info->set_role(id == 1 ? proto::ROLE_LEADER : proto::ROLE_FOLLOWER);
  }
  return r;
}

proto::Record MakeTick(std::int64_t k) {
  proto::Record r;
  proto::Tick* t = r.mutable_tick();
  t->set_tick(k);
  t->set_t_s(0.01 * static_cast<double>(k));
  for (int id = 1; id <= 2; ++id) {
    proto::RobotTick* rt = t->add_robots();
    const double v = static_cast<double>(k) + 0.1 * id;
    rt->set_robot_id(id);
    rt->set_role(id == 1 ? proto::ROLE_LEADER : proto::ROLE_FOLLOWER);
    rt->set_leader_id(id - 1);
    rt->set_x_m(v + 0.01);
    rt->set_y_m(-v);
    rt->set_theta_rad(v * 1e-3);
    rt->set_ref1(v + 1);
    rt->set_ref2(v + 2);
    rt->set_ref3(v + 3);
    rt->set_error1(1e-3 / (v + 1));
    rt->set_error2(-2e-3 / (v + 1));
    rt->set_error3(3e-3 / (v + 1));
    rt->set_tau1_nm(0.5 * v);
    rt->set_tau2_nm(-0.25 * v);
    rt->set_tau3_nm(0.125 * v);
    rt->set_z_hat1(v / 3);
    rt->set_z_hat2(v / 7);
    rt->set_z_hat3(v / 11);
    rt->set_e_hat2_1(v / 13);
    rt->set_e_hat2_2(v / 17);
    rt->set_e_hat2_3(v / 19);
    rt->set_saturated(k % 7 == 0);
    rt->set_step_status(k % 11 == 0 ? proto::STEP_DEGENERATE_GEOMETRY : proto::STEP_OK);
  }
  return r;
}

proto::Record MakeEvent(double t_s, const std::string& kind, int robot_id) {
  proto::Record r;
  proto::Event* e = r.mutable_event();
  e->set_t_s(t_s);
  e->set_kind(kind);
  e->set_robot_id(robot_id);
  e->set_detail("robot " + std::to_string(robot_id) + ": " + kind);
  return r;
}

proto::Record MakeFooter(std::int64_t ticks) {
  proto::Record r;
  proto::Footer* f = r.mutable_footer();
  f->set_ticks(ticks);
  f->set_wall_s(0.75);
  for (int id = 1; id <= 2; ++id) {
    proto::RobotGaps* g = f->add_gaps_per_robot();
    g->set_robot_id(id);
    g->set_gaps(id - 1);
  }
  return r;
}

// Writes the records; returns the end offset of each entry.
std::vector<std::uint64_t> WriteAll(const fs::path& path, const std::vector<proto::Record>& rs) {
  RecordWriter writer(path);
  std::vector<std::uint64_t> ends;
  for (const proto::Record& r : rs) {
    writer.Write(r);
    ends.push_back(static_cast<std::uint64_t>(writer.bytes_written()));
  }
  writer.Close();
  EXPECT_EQ(fs::file_size(path), ends.back());
  return ends;
}

struct ReadResult {
  std::vector<proto::Record> records;
  Status status = Status::kRecord;
  std::string error;
};

ReadResult ReadAll(const fs::path& path) {
  ReadResult result;
  RecordReader reader(path);
  proto::Record r;
  while ((result.status = reader.Next(r)) == Status::kRecord) result.records.push_back(r);
  result.error = reader.error();
  // Sticky: the end is reported again, and nothing more is read.
  EXPECT_EQ(reader.Next(r), result.status);
  EXPECT_LE(reader.offset(), reader.file_size_bytes());
  return result;
}

std::vector<proto::Record> SampleRun(int ticks) {
  std::vector<proto::Record> rs{MakeHeader()};
  for (int k = 0; k < ticks; ++k) {
    rs.push_back(MakeTick(k));
    if (k == ticks / 3) rs.push_back(MakeEvent(0.01 * k, "robot_lost", 2));
    if (k == 2 * ticks / 3) rs.push_back(MakeEvent(0.01 * k, "robot_rejoined", 2));
  }
  rs.push_back(MakeEvent(0.01 * ticks, "rechained", 1));
  rs.push_back(MakeFooter(ticks));
  return rs;
}

TEST(RecordCrc32, KnownVectors) {
  EXPECT_EQ(Crc32(""), 0x00000000u);
  EXPECT_EQ(Crc32("a"), 0xE8B7BE43u);
  EXPECT_EQ(Crc32("abc"), 0x352441C2u);
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  const std::string zeros(32, '\0');
  EXPECT_EQ(Crc32(zeros), 0x190A55ADu);
  const std::string ones(32, '\xFF');
  EXPECT_EQ(Crc32(ones), 0xFF6CAB0Bu);
}

TEST(RecordCrc32, InPiecesEqualsWhole) {
  const std::string text = "The quick brown fox jumps over the lazy dog";
  for (std::size_t cut = 0; cut <= text.size(); ++cut) {
    const std::string_view a(text.data(), cut), b(text.data() + cut, text.size() - cut);
    EXPECT_EQ(Crc32(b, Crc32(a)), Crc32(text)) << "cut at " << cut;
  }
}

// The definition, one bit at a time (no table): what the sliced tables must reproduce.
std::uint32_t BitwiseCrc32(std::string_view bytes) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (const char byte : bytes) {
    c ^= static_cast<unsigned char>(byte);
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

TEST(RecordCrc32, EqualsTheBitwiseDefinitionAtEveryLengthAndAlignment) {
  std::string buffer(300, '\0');
  std::uint32_t state = 12345;
  for (char& byte : buffer) {  // a fixed pseudo-random fill (LCG)
    state = state * 1103515245u + 12345u;
    byte = static_cast<char>(state >> 24);
  }
  for (std::size_t offset = 0; offset < 8; ++offset) {
    for (std::size_t size = 0; size + offset <= 280; ++size) {
      const std::string_view bytes(buffer.data() + offset, size);
      ASSERT_EQ(Crc32(bytes), BitwiseCrc32(bytes)) << "offset " << offset << ", size " << size;
    }
  }
}

TEST(RecordIo, FileStartsWithMagicAndLittleEndianFraming) {
  const fs::path path = TempPath("framing.record");
  const proto::Record event = MakeEvent(1.5, "robot_lost", 3);
  WriteAll(path, {event});
  const std::string bytes = ReadBytes(path);
  ASSERT_EQ(bytes.substr(0, kMagic.size()), kMagic);
  const std::string payload = event.SerializeAsString();
  ASSERT_EQ(bytes.size(), kMagic.size() + 8 + payload.size());
  auto u32_at = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i)
      v |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + i])) << (8 * i);
    return v;
  };
  EXPECT_EQ(u32_at(kMagic.size()), payload.size());
  EXPECT_EQ(u32_at(kMagic.size() + 4), Crc32(payload));
  EXPECT_EQ(bytes.substr(kMagic.size() + 8), payload);
}

TEST(RecordIo, RoundTripOfHeaderTicksEventsFooter) {
  const fs::path path = TempPath("roundtrip.record");
  const std::vector<proto::Record> written = SampleRun(100);
  WriteAll(path, written);
  const ReadResult read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kEnd) << read.error;
  EXPECT_TRUE(read.error.empty());
  ASSERT_EQ(read.records.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    std::string diff;
    MessageDifferencer differencer;
    differencer.ReportDifferencesToString(&diff);
    EXPECT_TRUE(differencer.Compare(written[i], read.records[i])) << "entry " << i << ": " << diff;
  }
  // A few fields by name, so the schema's meaning is pinned too.
  const proto::Header& h = read.records.front().header();
  EXPECT_EQ(h.scenario_name(), "unit");
  EXPECT_EQ(h.scenario_text(), "name: \"unit\"\nstep_s: 0.01\n");
  EXPECT_EQ(h.start_unix_ns(), 1'765'000'000'123'456'789);
  ASSERT_EQ(h.robots_size(), 2);
  EXPECT_EQ(h.robots(1).role(), proto::ROLE_FOLLOWER);
  const proto::Tick& t = read.records[1].tick();
  EXPECT_EQ(t.tick(), 0);
  ASSERT_EQ(t.robots_size(), 2);
  EXPECT_EQ(t.robots(1).tau1_nm(), 0.5 * 0.2);
  EXPECT_EQ(t.robots(1).z_hat3(), 0.2 / 11);
  EXPECT_EQ(t.robots(0).step_status(), proto::STEP_DEGENERATE_GEOMETRY);
  EXPECT_EQ(read.records.back().footer().ticks(), 100);
  EXPECT_EQ(read.records.back().footer().gaps_per_robot(1).gaps(), 1);
}

TEST(RecordIo, EmptyRunIsMagicOnlyAndACleanEnd) {
  const fs::path path = TempPath("empty.record");
  { RecordWriter writer(path); }
  EXPECT_EQ(ReadBytes(path), kMagic);
  const ReadResult read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kEnd);
  EXPECT_TRUE(read.records.empty());
}

TEST(RecordIo, TruncationAtEveryByteOfTheLastThreeEntries) {
  const fs::path original = TempPath("truncate_src.record");
  std::vector<proto::Record> written{MakeHeader()};
  for (int k = 0; k < 50; ++k) written.push_back(MakeTick(k));
  written.push_back(MakeEvent(0.5, "robot_lost", 2));
  written.push_back(MakeTick(50));
  written.push_back(MakeFooter(51));
  const std::vector<std::uint64_t> ends = WriteAll(original, written);
  const std::string bytes = ReadBytes(original);
  const std::uint64_t third_last_start = ends[ends.size() - 4];
  const fs::path path = TempPath("truncated.record");
  WriteBytes(path, bytes);
  int cuts = 0;
  for (std::uint64_t size = bytes.size(); size + 1 > third_last_start; --size) {
    fs::resize_file(path, size);
    std::size_t whole = 0;
    while (whole < ends.size() && ends[whole] <= size) ++whole;
    const bool at_boundary = whole > 0 && ends[whole - 1] == size;
    const ReadResult read = ReadAll(path);
    ASSERT_EQ(read.records.size(), whole) << "cut at " << size << ": " << read.error;
    for (std::size_t i = 0; i < whole; ++i) {
      ASSERT_TRUE(MessageDifferencer::Equals(read.records[i], written[i]))
          << "cut at " << size << ", entry " << i;
    }
    if (at_boundary) {
      EXPECT_EQ(read.status, Status::kEnd) << "cut at " << size << ": " << read.error;
    } else {
      EXPECT_EQ(read.status, Status::kTruncated) << "cut at " << size << ": " << read.error;
      EXPECT_NE(read.error.find("truncated at byte offset " + std::to_string(ends[whole - 1])),
                std::string::npos)
          << read.error;
      EXPECT_NE(read.error.find(path.string()), std::string::npos) << read.error;
    }
    ++cuts;
  }
  EXPECT_EQ(static_cast<std::uint64_t>(cuts), bytes.size() - third_last_start + 1);
  // And inside the magic: a cut-off (not a bad) magic.
  for (std::uint64_t size = 0; size < kMagic.size(); ++size) {
    WriteBytes(path, bytes.substr(0, size));
    const ReadResult read = ReadAll(path);
    EXPECT_TRUE(read.records.empty());
    EXPECT_EQ(read.status, Status::kTruncated) << "cut at " << size;
  }
}

TEST(RecordIo, EveryFlippedPayloadByteIsCorruptAtThatEntry) {
  const fs::path original = TempPath("corrupt_src.record");
  const std::vector<proto::Record> written = SampleRun(20);
  const std::vector<std::uint64_t> ends = WriteAll(original, written);
  const std::string bytes = ReadBytes(original);
  const std::size_t victim = 10;  // a Tick
  ASSERT_TRUE(written[victim].has_tick());
  const std::uint64_t start = ends[victim - 1];
  const fs::path path = TempPath("corrupt.record");
  for (std::uint64_t at = start + 8; at < ends[victim]; ++at) {
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0xFF);
    WriteBytes(path, damaged);
    const ReadResult read = ReadAll(path);
    ASSERT_EQ(read.status, Status::kCorrupt) << "byte " << at;
    ASSERT_EQ(read.records.size(), victim) << "byte " << at;
    for (std::size_t i = 0; i < victim; ++i) {
      ASSERT_TRUE(MessageDifferencer::Equals(read.records[i], written[i]));
    }
    EXPECT_NE(read.error.find("corrupt at byte offset " + std::to_string(start)), std::string::npos)
        << read.error;
    EXPECT_NE(read.error.find("CRC mismatch"), std::string::npos) << read.error;
  }
  // A flipped CRC byte is caught the same way.
  for (std::uint64_t at = start + 4; at < start + 8; ++at) {
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x01);
    WriteBytes(path, damaged);
    const ReadResult read = ReadAll(path);
    EXPECT_EQ(read.status, Status::kCorrupt);
    EXPECT_EQ(read.records.size(), victim);
  }
}

TEST(RecordIo, BadMagicIsCorruptAtOffsetZero) {
  const fs::path path = TempPath("badmagic.record");
  WriteAll(path, SampleRun(3));
  std::string bytes = ReadBytes(path);
  bytes[9] = '2';  // CONVOYREC2
  WriteBytes(path, bytes);
  ReadResult read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kCorrupt);
  EXPECT_TRUE(read.records.empty());
  EXPECT_NE(read.error.find("corrupt at byte offset 0: bad magic"), std::string::npos)
      << read.error;
  EXPECT_NE(read.error.find(path.string()), std::string::npos) << read.error;

  WriteBytes(path, "name: \"paper-sim\"\n");  // a scenario, not a record
  read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kCorrupt);
  WriteBytes(path, "CONV");  // short and wrong
  EXPECT_EQ(ReadAll(path).status, Status::kTruncated);
  WriteBytes(path, "XONV");
  EXPECT_EQ(ReadAll(path).status, Status::kCorrupt);
}

std::string Entry(std::uint32_t length, std::uint32_t crc, const std::string& payload) {
  std::string out;
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(length >> (8 * i)));
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(crc >> (8 * i)));
  return out + payload;
}

TEST(RecordIo, AbsurdOrZeroLengthIsCorruptNotAnAllocation) {
  const fs::path path = TempPath("absurd.record");
  const std::string good = MakeEvent(0, "robot_lost", 1).SerializeAsString();
  const std::string first = std::string(kMagic) + Entry(good.size(), Crc32(good), good);
  for (const std::uint32_t length : {0xFFFFFFFFu, kMaxPayloadBytes + 1, 0x7FFFFFFFu}) {
    WriteBytes(path, first + Entry(length, 0, std::string(100, 'x')));
    const ReadResult read = ReadAll(path);
    EXPECT_EQ(read.status, Status::kCorrupt) << length;
    EXPECT_EQ(read.records.size(), 1u);
    EXPECT_NE(read.error.find("corrupt at byte offset " + std::to_string(first.size()) +
                              ": absurd entry length"),
              std::string::npos)
        << read.error;
  }
  // Zeros (what a crashed file system may leave at the tail) are not an empty record.
  WriteBytes(path, first + std::string(64, '\0'));
  ReadResult read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kCorrupt);
  EXPECT_NE(read.error.find("length 0"), std::string::npos) << read.error;
  // A well-framed payload that is not a Record (or has no body).
  const std::string junk = "\xFF\xFF\xFF";
  WriteBytes(path, first + Entry(junk.size(), Crc32(junk), junk));
  read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kCorrupt);
  EXPECT_EQ(read.records.size(), 1u);
  const std::string no_body = "\x28\x01";  // field 5, varint 1: an unknown field only
  WriteBytes(path, first + Entry(no_body.size(), Crc32(no_body), no_body));
  read = ReadAll(path);
  EXPECT_EQ(read.status, Status::kCorrupt);
  EXPECT_NE(read.error.find("no body"), std::string::npos) << read.error;
}

TEST(RecordIo, OpenErrorsNameThePath) {
  try {
    RecordReader reader("/nonexistent/dir/run.record");
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/run.record"), std::string::npos);
  }
  try {
    RecordWriter writer("/nonexistent/dir/run.record");
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/dir/run.record"), std::string::npos);
  }
  RecordWriter writer(TempPath("closed.record"));
  EXPECT_THROW(writer.Write(proto::Record()), std::runtime_error);  // no body
  writer.Close();
  EXPECT_THROW(writer.Write(MakeTick(0)), std::runtime_error);
}

TEST(RecordIo, KilledWriterLeavesAReadableFile) {
  const fs::path path = TempPath("killed.record");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ready[0]);
    // Slow enough (about 70 kB/s) that the stdio buffer does not fill within the run: what
    // survives is what the once-a-second flush handed to the OS.
    const auto start = std::chrono::steady_clock::now();
    RecordWriter writer(path);
    writer.Write(MakeHeader());
    const char byte = 1;
    if (::write(ready[1], &byte, 1) != 1) ::_exit(3);
    for (std::int64_t k = 0;; ++k) {
      proto::Record tick = MakeTick(k);
      // t_s: the writer's wall time since it started, so the test can see how much survived.
      tick.mutable_tick()->set_t_s(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      writer.Write(tick);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  const ReadResult read = ReadAll(path);
  EXPECT_TRUE(read.status == Status::kEnd || read.status == Status::kTruncated)
      << ToString(read.status) << ": " << read.error;
  ASSERT_GE(read.records.size(), 2u);
  ASSERT_TRUE(read.records.front().has_header());
  for (std::size_t i = 1; i < read.records.size(); ++i) {
    ASSERT_TRUE(read.records[i].has_tick());
    ASSERT_EQ(read.records[i].tick().tick(), static_cast<std::int64_t>(i - 1));
  }
  const double last_t_s = read.records.back().tick().t_s();
  // Killed 1.5 s after its start: everything up to its last flush (at most 1 s before) is there.
  EXPECT_GE(last_t_s, 1.0) << read.records.size() - 1 << " ticks, " << read.error;
  std::printf("killed writer: %zu ticks readable, last at %.3f s of 1.5 s, end: %s\n",
              read.records.size() - 1, last_t_s, ToString(read.status));
}

}  // namespace
}  // namespace convoy::record
