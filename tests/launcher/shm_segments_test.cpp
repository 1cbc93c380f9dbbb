// RemoveOrphanedDataSharingSegments removes only data-sharing segments that no process maps and
// that are old enough: a live participant's (mapped) and one just created stay, and so does
// any other file.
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

TEST(ShmSegments, OnlyOldUnmappedDataSharingSegmentsAreRemoved) {
  const fs::path dir =
      fs::temp_directory_path() / ("convoy_shm_segments_test_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path orphan = MakeFile(dir, "fast_datasharing_01.0f.aa_0.0.2.4", true);
  const fs::path live = MakeFile(dir, "fast_datasharing_01.0f.bb_0.0.2.4", true);
  const fs::path fresh = MakeFile(dir, "fast_datasharing_01.0f.cc_0.0.2.4", false);
  const fs::path other = MakeFile(dir, "fastrtps_port7411", true);
  const int fd = open(live.c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  void* mapping = mmap(nullptr, 4096, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  ASSERT_NE(mapping, MAP_FAILED);

  EXPECT_EQ(RemoveOrphanedDataSharingSegments(dir, 10s), 1);
  EXPECT_FALSE(fs::exists(orphan)) << "old and mapped by no process";
  EXPECT_TRUE(fs::exists(live)) << "mapped by this process";
  EXPECT_TRUE(fs::exists(fresh)) << "younger than the minimum age";
  EXPECT_TRUE(fs::exists(other)) << "not a data-sharing segment";
  EXPECT_EQ(RemoveOrphanedDataSharingSegments(dir, 10s), 0) << "nothing more to remove";

  munmap(mapping, 4096);
  EXPECT_EQ(RemoveOrphanedDataSharingSegments(dir, 10s), 1) << "unmapped now";
  EXPECT_FALSE(fs::exists(live));
  EXPECT_EQ(RemoveOrphanedDataSharingSegments(dir / "missing", 10s), 0) << "no such directory";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace convoy::launcher
