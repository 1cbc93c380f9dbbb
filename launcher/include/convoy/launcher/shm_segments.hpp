#pragma once
// Fast DDS data-sharing segments (fast_datasharing_<guid>_<entity> in /dev/shm) outlive a
// process that was killed: `fastdds shm clean` removes the shared-memory transport's dead
// segments, not these. A launch with faults (or a failure) left one or two per killed process,
// about 21 kB each, for good: 775 of them after an afternoon of N = 100 launches.
#include <chrono>
#include <filesystem>

namespace convoy::launcher {

// The same holds for the port files (fastrtps_port<N> and sem.fastrtps_port<N>_mutex) of the
// ports participants take for themselves, unique per process (dds::kOwnSharedMemoryPortBase): every
// process leaves two or more behind, even on a clean exit. A well-known port's files are left
// alone: the next participant with that participant id reuses them.
//
// Removes the data-sharing segments and own-port files in `dir` that no process on the
// host maps (none of /proc/<pid>/maps names them) and that are older than `min_age` (a segment
// being created is not mapped yet). Returns how many it removed; one it may not remove
// (another user's) stays.
int RemoveOrphanedSegments(const std::filesystem::path& dir, std::chrono::seconds min_age);

}  // namespace convoy::launcher
