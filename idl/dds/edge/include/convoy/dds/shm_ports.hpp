#pragma once
// Where the shared-memory port numbers of convoy's participants start, apart from the rest of
// the DDS edge so that code which only cleans up after them (the launcher's
// launcher/src/shm_segments.cpp) does not pull in Fast DDS's headers.
#include <cstdint>

namespace convoy::dds {

// The shared-memory ports a participant takes for itself (for discovery and user data) are
// kOwnSharedMemoryPortBase + its process id (and + k * 2^22 for the process's k-th further port):
// never a well-known port, never reused while their process lives (participant.cpp).
inline constexpr std::uint32_t kOwnSharedMemoryPortBase = 1u << 24;

}  // namespace convoy::dds
