#include "convoy/domain/enums.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace convoy::domain {
namespace {

TEST(DomainEnums, RoleTextRoundTripsAndIsUnique) {
  std::set<std::string> seen;
  for (Role role : {Role::kLeader, Role::kFollower, Role::kOut}) {
    const std::string text = ToString(role);
    EXPECT_TRUE(seen.insert(text).second) << text;
    ASSERT_TRUE(RoleFromString(text).has_value()) << text;
    EXPECT_EQ(*RoleFromString(text), role);
  }
  EXPECT_FALSE(RoleFromString("captain").has_value());
  EXPECT_FALSE(RoleFromString("").has_value());
}

}  // namespace
}  // namespace convoy::domain
