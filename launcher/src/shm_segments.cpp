#include "convoy/launcher/shm_segments.hpp"

#include <exception>
#include <fstream>
#include <set>
#include <string>
#include <system_error>

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kDataSharingPrefix = "fast_datasharing_";

// Every file mapped by a process whose maps this process may read.
std::set<std::string> MappedFiles() {
  std::set<std::string> mapped;
  std::error_code error;
  for (fs::directory_iterator it("/proc", error), end; !error && it != end; it.increment(error)) {
    const fs::directory_entry& entry = *it;
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps(entry.path() / "maps");  // gone or not ours: nothing read
    std::string line;
    while (std::getline(maps, line)) {
      const std::size_t path = line.find('/');
      if (path != std::string::npos) mapped.insert(line.substr(path));
    }
  }
  return mapped;
}

}  // namespace

int RemoveOrphanedDataSharingSegments(const fs::path& dir, std::chrono::seconds min_age) {
  int removed = 0;
  // Best effort, and never a throw into the launcher's exit path: a directory that cannot be
  // listed (or changes under the listing) ends the cleanup with what it removed so far.
  try {
    std::error_code error;
    std::set<std::string> mapped;
    bool scanned = false;
    const auto now = fs::file_time_type::clock::now();
    std::error_code listing;
    for (fs::directory_iterator it(dir, listing), end; !listing && it != end;
         it.increment(listing)) {
      const fs::directory_entry& entry = *it;
      const std::string name = entry.path().filename().string();
      if (name.rfind(kDataSharingPrefix, 0) != 0) continue;
      const auto written = entry.last_write_time(error);
      if (error || now - written < min_age) continue;
      if (!scanned) {
        mapped = MappedFiles();
        scanned = true;
      }
      if (mapped.count(entry.path().string()) != 0) continue;
      if (fs::remove(entry.path(), error)) ++removed;
    }
  } catch (const std::exception&) {
  }
  return removed;
}

}  // namespace convoy::launcher
