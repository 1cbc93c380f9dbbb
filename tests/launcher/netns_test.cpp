// The netns layout (names, addresses) and the nft rule sets of the network faults, without
// creating anything: the names must carry the launcher's pid (so a later launch can tell a dead
// launcher's namespaces), fit Linux's 15-character interface names, and the base station must
// be .1 (where the discovery server listens).
#include "convoy/launcher/netns.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

namespace convoy::launcher {
namespace {

using ::testing::HasSubstr;

std::vector<scenario::HostConfig> Hosts() {
  std::vector<scenario::HostConfig> hosts;
  for (int id = 1; id <= 3; ++id) hosts.push_back({"robot-" + std::to_string(id), {id}, false, ""});
  hosts.push_back({"base-station", {}, true, ""});  // not first: addresses do not follow order
  return hosts;
}

TEST(NetnsLayout, NamesCarryThePidAndAddressesAreUniqueWithTheBaseStationFirst) {
  const NetnsLayout layout = MakeNetnsLayout(4194304, 17, Hosts());
  EXPECT_EQ(layout.switch_netns, "convoy-4194304-switch");
  EXPECT_EQ(layout.subnet, "10.213.17.0/24");
  EXPECT_EQ(layout.launcher_address, "10.213.17.254");
  EXPECT_LE(layout.uplink.size(), 15u) << layout.uplink;
  EXPECT_EQ(layout.BaseStation().address, "10.213.17.1");
  EXPECT_EQ(layout.BaseStation().netns, "convoy-4194304-base-station");
  std::set<std::string> addresses{layout.launcher_address};
  for (const NetnsHost& host : layout.hosts) {
    EXPECT_TRUE(addresses.insert(host.address).second) << host.address << " twice";
    EXPECT_LE(host.port.size(), 15u) << host.port << ": longer than an interface name may be";
    EXPECT_EQ(host.netns.rfind(kNetnsPrefix, 0), 0u);
  }
  EXPECT_EQ(layout.Host("robot-1").address, "10.213.17.2");
  EXPECT_EQ(layout.Host("robot-3").address, "10.213.17.4");
  EXPECT_THROW(layout.Host("robot-9"), std::out_of_range);
  EXPECT_THROW(MakeNetnsLayout(1, 0, {}), std::invalid_argument);
}

TEST(NetnsRules, PartitionDropsBothWaysOnlyTheGivenAddresses) {
  const std::string rules = PartitionRules({"10.213.0.1", "10.213.0.3"});
  // Replaces an earlier version of its own table, and only that.
  EXPECT_THAT(rules, HasSubstr("delete table inet convoy_partition"));
  EXPECT_THAT(rules, HasSubstr("hook input"));
  EXPECT_THAT(rules, HasSubstr("ip saddr { 10.213.0.1, 10.213.0.3 } drop"));
  EXPECT_THAT(rules, HasSubstr("hook output"));
  EXPECT_THAT(rules, HasSubstr("ip daddr { 10.213.0.1, 10.213.0.3 } drop"));
}

TEST(NetnsRules, LossDropsThePercentageInHundredthsAndSparesTheLauncher) {
  const std::string rules = LossRules(12.5, "10.213.0.254");
  EXPECT_THAT(rules, HasSubstr("delete table inet convoy_loss"));
  EXPECT_THAT(rules, HasSubstr("iifname \"eth0\" ip saddr != 10.213.0.254"));
  EXPECT_THAT(rules, HasSubstr("numgen random mod 10000 < 1250 drop"));
  EXPECT_THAT(LossRules(100, "x"), HasSubstr("< 10000 drop"));
}

}  // namespace
}  // namespace convoy::launcher
