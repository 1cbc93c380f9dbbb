#include "convoy/launcher/shm_segments.hpp"

#include <exception>
#include <fstream>
#include <set>
#include <string>
#include <string_view>
#include <system_error>

#include "convoy/dds/shm_ports.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kDataSharingPrefix = "fast_datasharing_";
constexpr std::string_view kPortPrefix = "fastrtps_port";
constexpr std::string_view kPortMutexPrefix = "sem.fastrtps_port";

// A port file of a participant's own port (shm_ports.hpp) or its mutex: the prefix, then a port
// number of at least dds::kOwnSharedMemoryPortBase, then nothing (the port) or "_mutex".
bool IsOwnPortFile(const std::string& name) {
  std::string_view rest = name;
  std::string_view suffix;
  if (rest.rfind(kPortMutexPrefix, 0) == 0) {
    rest.remove_prefix(kPortMutexPrefix.size());
    suffix = "_mutex";
  } else if (rest.rfind(kPortPrefix, 0) == 0) {
    rest.remove_prefix(kPortPrefix.size());
  } else {
    return false;
  }
  if (rest.size() <= suffix.size() || rest.substr(rest.size() - suffix.size()) != suffix) {
    return false;
  }
  const std::string_view digits = rest.substr(0, rest.size() - suffix.size());
  if (digits.empty() || digits.size() > 10 ||
      digits.find_first_not_of("0123456789") != std::string_view::npos) {
    return false;
  }
  return std::stoull(std::string(digits)) >= dds::kOwnSharedMemoryPortBase;
}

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

int RemoveOrphanedSegments(const fs::path& dir, std::chrono::seconds min_age) {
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
      if (name.rfind(kDataSharingPrefix, 0) != 0 && !IsOwnPortFile(name)) continue;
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
