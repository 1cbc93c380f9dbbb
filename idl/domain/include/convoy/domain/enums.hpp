#pragma once
// The convoy's enums, each with one string table (ToString / the matching FromString). The
// wire (msg::), record (record::proto::) and text forms of each are converted in
// convoy/convert/; tests/domain holds every enum's round trip.
#include <optional>
#include <string_view>

namespace convoy::domain {

// A robot's role in the chain: the leader tracks q*(t), a follower keeps eta*(t) to its
// leader, an out robot brakes to standstill and holds.
enum class Role { kLeader, kFollower, kOut };
const char* ToString(Role role);
std::optional<Role> RoleFromString(std::string_view text);

}  // namespace convoy::domain
