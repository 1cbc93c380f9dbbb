#include "convoy/domain/enums.hpp"

namespace convoy::domain {

const char* ToString(Role role) {
  switch (role) {
    case Role::kLeader:
      return "leader";
    case Role::kFollower:
      return "follower";
    case Role::kOut:
      return "out";
  }
  return "unknown";
}

std::optional<Role> RoleFromString(std::string_view text) {
  for (Role role : {Role::kLeader, Role::kFollower, Role::kOut}) {
    if (text == ToString(role)) return role;
  }
  return std::nullopt;
}

}  // namespace convoy::domain
