// convoy ctl against a SupervisorApp with 10 fake agents (convoy-10): remove robot 3 -> robot 4
// follows 2; reinsert restores; list shows the robots; an invalid formation (d = 0) and an
// unknown robot are rejected; a valid formation is applied; a robot that reports another epoch
// than the command's fails it, one that reports nothing cannot confirm it.
#include "convoy/supervisor/ctl.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "supervisor_test_support.hpp"

namespace convoy::supervisor {
namespace {

using namespace std::chrono_literals;
using testing::FakeAgents;
using testing::Observer;
using testing::SupervisorThread;
using testing::WaitUntil;

class CtlTest : public ::testing::Test {
 protected:
  CtlTest()
      : domain_id_(testing::TestDomainId()),
        observer_(domain_id_),
        supervisor_(testing::Convoy10(), domain_id_),
        agents_(domain_id_, 10) {
    options_.domain_id = domain_id_;
  }
  void SetUp() override {
    ASSERT_TRUE(WaitUntil([&] { return observer_.Assignment(10).has_value(); }, 20s));
  }

  std::uint32_t domain_id_;
  Observer observer_;
  SupervisorThread supervisor_;
  FakeAgents agents_;
  CtlOptions options_;
};

TEST_F(CtlTest, RemoveReinsertAndList) {
  std::ostringstream removed;
  ASSERT_EQ(CtlRemove(options_, 3, removed), 0) << removed.str();
  EXPECT_NE(removed.str().find("robot 3: out"), std::string::npos) << removed.str();
  EXPECT_NE(removed.str().find("robot 4: follower of 2"), std::string::npos) << removed.str();
  EXPECT_TRUE(WaitUntil([&] { return observer_.Follows(4, 2); }, 2s));
  EXPECT_EQ(observer_.Assignment(3)->role(), msg::ROLE_OUT);

  // It stays out although its agent is alive.
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(observer_.Assignment(3)->role(), msg::ROLE_OUT);

  std::ostringstream list;
  ASSERT_EQ(CtlList(options_, list), 0) << list.str();
  std::istringstream rows(list.str());
  std::string line;
  int robot_rows = 0;
  bool robot_3_out = false;
  std::getline(rows, line);  // header
  EXPECT_NE(line.find("robot"), std::string::npos) << line;
  while (std::getline(rows, line)) {
    ++robot_rows;
    std::istringstream fields(line);
    int id = 0;
    std::string role;
    fields >> id >> role;
    if (id == 3) robot_3_out = role == "out";
    EXPECT_NE(line.find("alive"), std::string::npos) << line;
  }
  EXPECT_EQ(robot_rows, 10) << list.str();
  EXPECT_TRUE(robot_3_out) << list.str();

  std::ostringstream reinserted;
  ASSERT_EQ(CtlReinsert(options_, 3, reinserted), 0) << reinserted.str();
  EXPECT_NE(reinserted.str().find("robot 4: follower of 3"), std::string::npos) << reinserted.str();
  EXPECT_TRUE(WaitUntil([&] { return observer_.Follows(3, 2) && observer_.Follows(4, 3); }, 2s));
  EXPECT_TRUE(observer_.HasEvent("command", 3));
}

TEST_F(CtlTest, InvalidFormationAndUnknownRobotAreRejected) {
  const std::uint32_t epoch = observer_.Epoch(4);
  control::FormationReference zero;
  zero.offset = control::Vec3(0.0, 0.5, 0.0);
  std::ostringstream rejected;
  EXPECT_EQ(CtlSetFormation(options_, 4, zero, rejected), 1);
  EXPECT_NE(rejected.str().find("rejected"), std::string::npos) << rejected.str();
  EXPECT_TRUE(WaitUntil([&] { return observer_.HasEvent("command_rejected", 4); }, 2s));

  std::ostringstream unknown;
  EXPECT_EQ(CtlRemove(options_, 42, unknown), 1);
  EXPECT_NE(unknown.str().find("unknown robot"), std::string::npos) << unknown.str();
  EXPECT_EQ(observer_.Epoch(4), epoch);

  control::FormationReference wider;
  wider.offset = control::Vec3(0.6, 0.5, 0.0);
  std::ostringstream accepted;
  ASSERT_EQ(CtlSetFormation(options_, 4, wider, accepted), 0) << accepted.str();
  EXPECT_NE(accepted.str().find("robot 4: follower of 3 (d 0.6 m"), std::string::npos)
      << accepted.str();
  ASSERT_TRUE(WaitUntil([&] { return observer_.Epoch(4) > epoch; }, 2s));
  EXPECT_DOUBLE_EQ(observer_.Assignment(4)->formation().d_m(), 0.6);
  EXPECT_DOUBLE_EQ(observer_.Assignment(4)->formation().alpha_rad(), 0.5);
}

TEST_F(CtlTest, ARobotThatDoesNotApplyTheCommandFailsIt) {
  // Robot 3 holds an assignment of epoch 5000 the supervisor did not issue: the supervisor
  // accepts the removal, but robot 3 never reports the new epoch in force.
  agents_.Pin(3, 5000);
  std::ostringstream removed;
  EXPECT_EQ(CtlRemove(options_, 3, removed), 1) << removed.str();
  EXPECT_NE(removed.str().find("accepted"), std::string::npos) << removed.str();
  EXPECT_NE(removed.str().find("robot 3: NOT applied: its status reports epoch 5000"),
            std::string::npos)
      << removed.str();
  EXPECT_NE(removed.str().find("robot 4: applied"), std::string::npos) << removed.str();
  EXPECT_NE(removed.str().find("1 robot(s) did not apply"), std::string::npos) << removed.str();
}

TEST_F(CtlTest, ARobotWhoseAgentIsSilentCannotConfirmButIsRemoved) {
  agents_.SetAlive(3, false);
  std::ostringstream removed;
  EXPECT_EQ(CtlRemove(options_, 3, removed), 0) << removed.str();
  EXPECT_NE(removed.str().find("robot 3: no status heard from its agent: cannot confirm"),
            std::string::npos)
      << removed.str();
  EXPECT_NE(removed.str().find("robot 4: applied"), std::string::npos) << removed.str();
}

TEST(Ctl, NoSupervisorIsReported) {
  CtlOptions options;
  options.domain_id = testing::TestDomainId();
  options.listen_s = 0.3;
  std::ostringstream out;
  EXPECT_EQ(CtlRemove(options, 3, out), 1);
  EXPECT_NE(out.str().find("no supervisor"), std::string::npos) << out.str();
  std::ostringstream list;
  EXPECT_EQ(CtlList(options, list), 1);
}

// The CLI11 builder: options before or after the command, --scenario for the domain.
int ParseCtl(std::vector<std::string> args) {
  CLI::App app{"test"};
  int exit_code = -1;
  AddCtlCommand(app, exit_code);
  args.insert(args.begin(), "convoy");
  std::vector<const char*> argv;
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& error) {
    return 100 + app.exit(error);
  }
  return exit_code;
}

TEST(CtlCommandLine, RunsTheChosenCommand) {
  const std::string domain = std::to_string(testing::TestDomainId());
  // No supervisor on that domain: 1 after the (short) wait.
  EXPECT_EQ(ParseCtl({"ctl", "--domain", domain, "--listen-s", "0.2", "remove", "3"}), 1);
  EXPECT_EQ(ParseCtl({"ctl", "reinsert", "3", "--domain", domain, "--listen-s", "0.2"}), 1);
  EXPECT_EQ(ParseCtl({"ctl", "--domain", domain, "--listen-s", "0.2", "set-formation", "4", "--d-m",
                      "0.5", "--alpha-rad", "0.7"}),
            1);
  // Bad input.
  EXPECT_EQ(ParseCtl({"ctl", "--scenario", "/nonexistent.pbtxt", "list"}), 2);
  EXPECT_GE(ParseCtl({"ctl", "set-formation", "4", "--alpha-rad", "0.7"}), 100);  // no --d-m
  EXPECT_GE(ParseCtl({"ctl"}), 100);                                              // no command
}

}  // namespace
}  // namespace convoy::supervisor
