// RemoveOrphanedSegments removes only the data-sharing segments and own-port files that
// no process maps and that are old enough: a live participant's (mapped) and one just created
// stay, and so does any other file (a well-known port's, reused by the next participant).
#include "convoy/launcher/shm_segments.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path MakeFile(const fs::path& dir, const std::string& name, bool old) {
  const fs::path path = dir / name;
  std::ofstream(path) << std::string(4096, 'x');
  if (old) fs::last_write_time(path, fs::file_time_type::clock::now() - 1h);
  return path;
}

TEST(ShmSegments, OnlyOldUnmappedSegmentsAndOwnPortFilesAreRemoved) {
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_shm_segments_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path orphan = MakeFile(dir, "fast_datasharing_01.0f.aa_0.0.2.4", true);
  const fs::path live = MakeFile(dir, "fast_datasharing_01.0f.bb_0.0.2.4", true);
  const fs::path fresh = MakeFile(dir, "fast_datasharing_01.0f.cc_0.0.2.4", false);
  const fs::path other = MakeFile(dir, "fastrtps_port7411", true);
  const fs::path other_mutex = MakeFile(dir, "sem.fastrtps_port7411_mutex", true);
  const fs::path own_port = MakeFile(dir, "fastrtps_port16800000", true);
  const fs::path own_port_mutex = MakeFile(dir, "sem.fastrtps_port16800000_mutex", true);
  const fs::path not_a_port = MakeFile(dir, "fastrtps_port16800000x", true);
  const int fd = open(live.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* mapping = mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  ASSERT_NE(mapping, MAP_FAILED);

  EXPECT_EQ(RemoveOrphanedSegments(dir, 10s), 3);
  EXPECT_FALSE(fs::exists(orphan)) << "old and mapped by no process";
  EXPECT_FALSE(fs::exists(own_port))
      << "a participant's own port (>= dds::kOwnSharedMemoryPortBase)";
  EXPECT_FALSE(fs::exists(own_port_mutex)) << "its mutex";
  EXPECT_TRUE(fs::exists(live)) << "mapped by this process";
  EXPECT_TRUE(fs::exists(fresh)) << "younger than the minimum age";
  EXPECT_TRUE(fs::exists(other)) << "a well-known port: reused by the next participant";
  EXPECT_TRUE(fs::exists(other_mutex));
  EXPECT_TRUE(fs::exists(not_a_port));
  EXPECT_EQ(RemoveOrphanedSegments(dir, 10s), 0) << "nothing more to remove";

  munmap(mapping, 4096);
  EXPECT_EQ(RemoveOrphanedSegments(dir, 10s), 1) << "unmapped now";
  EXPECT_FALSE(fs::exists(live));
  EXPECT_EQ(RemoveOrphanedSegments(dir / "missing", 10s), 0) << "no such directory";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace convoy::launcher
