#include "convoy/supervisor/formation_plan.hpp"

#include <gtest/gtest.h>

#include "chain_robots.hpp"

namespace convoy::supervisor {
namespace {

using domain::Role;

// A chain 1 <- 2 <- 3 <- ... <- n.
FormationPlan Chain(int n) { return FormationPlan(testing::ChainRobots(n), control::Circle{}); }

TEST(FormationPlan, ChainStartsAsConfigured) {
  const FormationPlan plan = Chain(4);
  EXPECT_EQ(plan.AssignmentOf(1).role, Role::kLeader);
  for (int id = 2; id <= 4; ++id) {
    EXPECT_EQ(plan.AssignmentOf(id).role, Role::kFollower);
    EXPECT_EQ(plan.AssignmentOf(id).leader_id, id - 1);
  }
  EXPECT_EQ(plan.epoch(), 1u);
}

TEST(FormationPlan, LostRobotsFollowerFollowsItsLeaderAndReturnRestores) {
  FormationPlan plan = Chain(10);
  const auto lost = plan.MarkLost(5);
  ASSERT_EQ(lost.size(), 2u);  // 5 goes out, 6 re-chains
  EXPECT_EQ(plan.AssignmentOf(5).role, Role::kOut);
  EXPECT_EQ(plan.AssignmentOf(6).leader_id, 4);
  EXPECT_EQ(plan.AssignmentOf(7).leader_id, 6);
  EXPECT_EQ(lost[1].Describe(), "follower of 5 -> follower of 4");
  EXPECT_EQ(plan.epoch(), 2u);

  const auto back = plan.MarkPresent(5);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(plan.AssignmentOf(5).leader_id, 4);
  EXPECT_EQ(plan.AssignmentOf(6).leader_id, 5);
  EXPECT_EQ(plan.epoch(), 3u);
}

TEST(FormationPlan, ConsecutiveLossesSkipToNearestPresentAncestor) {
  FormationPlan plan = Chain(6);
  plan.MarkLost(3);
  plan.MarkLost(4);
  EXPECT_EQ(plan.AssignmentOf(5).leader_id, 2);
  plan.MarkPresent(3);
  EXPECT_EQ(plan.AssignmentOf(5).leader_id, 3);
}

TEST(FormationPlan, LostRootHandsTheTrajectoryToTheFirstOrphan) {
  // Tree: 1 leads 2 and 3; 2 leads 4.
  std::vector<ConfiguredRobot> robots(4);
  robots[0].id = 1;
  robots[1].id = 2, robots[1].leader_id = 1;
  robots[2].id = 3, robots[2].leader_id = 1;
  robots[3].id = 4, robots[3].leader_id = 2;
  FormationPlan plan(robots, control::Circle{});
  plan.MarkLost(1);
  EXPECT_EQ(plan.AssignmentOf(2).role, Role::kLeader);
  EXPECT_TRUE(std::holds_alternative<control::Circle>(plan.AssignmentOf(2).trajectory));
  EXPECT_EQ(plan.AssignmentOf(3).role, Role::kFollower);
  EXPECT_EQ(plan.AssignmentOf(3).leader_id, 2);
  EXPECT_EQ(plan.AssignmentOf(4).leader_id, 2);
}

TEST(FormationPlan, BehindAChangeAreTheRobotsWhoseLeaderChainPassesThroughIt) {
  // Tree: 1 leads 2 and 3; 2 leads 4, 4 leads 5; 3 leads 6.
  std::vector<ConfiguredRobot> robots(6);
  robots[0].id = 1;
  robots[1].id = 2, robots[1].leader_id = 1;
  robots[2].id = 3, robots[2].leader_id = 1;
  robots[3].id = 4, robots[3].leader_id = 2;
  robots[4].id = 5, robots[4].leader_id = 4;
  robots[5].id = 6, robots[5].leader_id = 3;
  FormationPlan plan(robots, control::Circle{});
  EXPECT_EQ(plan.Behind({2}), (std::vector<int>{4, 5}));
  EXPECT_EQ(plan.Behind({3}), (std::vector<int>{6}));
  EXPECT_EQ(plan.Behind({2, 4}), (std::vector<int>{5}));  // the changed ones left out
  EXPECT_EQ(plan.Behind({5}), (std::vector<int>{}));
  EXPECT_EQ(plan.Behind({1}), (std::vector<int>{2, 3, 4, 5, 6}));
  // 4 lost: 5 follows 2 now, and is behind 2 still; a missing robot is behind nothing.
  plan.MarkLost(4);
  EXPECT_EQ(plan.Behind({2}), (std::vector<int>{5}));
  EXPECT_EQ(plan.Behind({4}), (std::vector<int>{}));
}

TEST(FormationPlan, RepeatedOrUnknownReportsChangeNothing) {
  FormationPlan plan = Chain(3);
  EXPECT_FALSE(plan.MarkLost(2).empty());
  EXPECT_TRUE(plan.MarkLost(2).empty());
  EXPECT_TRUE(plan.MarkLost(99).empty());
  EXPECT_TRUE(plan.MarkPresent(1).empty());
  EXPECT_EQ(plan.epoch(), 2u);
  EXPECT_EQ(plan.AssignmentOf(99).role, Role::kOut);
}

TEST(FormationPlan, SetFormationBumpsEpochAndCarriesReference) {
  FormationPlan plan = Chain(2);
  control::FormationReference ref;
  ref.offset = control::Vec3(0.6, 0.0, 0.0);
  EXPECT_EQ(plan.SetFormation(2, ref).size(), 1u);
  EXPECT_EQ(plan.epoch(), 2u);
  EXPECT_DOUBLE_EQ(plan.AssignmentOf(2).formation.offset[0], 0.6);
}

}  // namespace
}  // namespace convoy::supervisor
