// convoy sweep without running anything: axes from the command line, the grid's order and
// names, its bounds, and the emitted command lines (quoted so that a shell gives back the same
// words).
#include "convoy/launcher/sweep.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace convoy::launcher {
namespace {

using testing::HasSubstr;

std::string ErrorOf(const std::string& axis) {
  try {
    ParseSweepAxis(axis);
  } catch (const std::exception& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(Sweep, AnAxisIsAFieldOfTheSchemaAndItsDistinctValues) {
  EXPECT_EQ(ParseSweepAxis("robot_defaults.formation.d_m=0.3,0.4,0.5"),
            (SweepAxis{"robot_defaults.formation.d_m", {"0.3", "0.4", "0.5"}}));
  EXPECT_EQ(ParseSweepAxis("controller.type=ADRC"), (SweepAxis{"controller.type", {"ADRC"}}));
  EXPECT_THAT(ErrorOf("controller.type"), HasSubstr("expected FIELD=V1,V2,..."));
  EXPECT_THAT(ErrorOf("controller.type="), HasSubstr("expected FIELD=V1,V2,..."));
  EXPECT_THAT(ErrorOf("step_s=0.01,,0.02"), HasSubstr("an empty value"));
  EXPECT_THAT(ErrorOf("step_s=0.01,0.01"), HasSubstr("the value 0.01 is listed twice"));
  EXPECT_THAT(ErrorOf("controller.kind=ADRC"), HasSubstr("no field 'kind' in Controller"));
}

TEST(Sweep, TheGridIsTheProductWithTheLastAxisFastest) {
  const std::vector<SweepRun> runs = ExpandGrid(
      {{"controller.type", {"ADRC", "SLIDING_MODE"}}, {"step_s", {"0.01", "0.02", "0.005"}}});
  ASSERT_EQ(runs.size(), 6u);
  EXPECT_EQ(runs[0].name, "run-0001");
  EXPECT_EQ(runs[5].name, "run-0006");
  const std::vector<std::pair<std::string, std::string>> expected{
      {"ADRC", "0.01"},         {"ADRC", "0.02"},         {"ADRC", "0.005"},
      {"SLIDING_MODE", "0.01"}, {"SLIDING_MODE", "0.02"}, {"SLIDING_MODE", "0.005"}};
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ASSERT_EQ(runs[i].overrides.size(), 2u);
    EXPECT_EQ(runs[i].overrides[0].path, "controller.type");
    EXPECT_EQ(runs[i].overrides[0].value, expected[i].first) << i;
    EXPECT_EQ(runs[i].overrides[1].value, expected[i].second) << i;
  }
}

TEST(Sweep, TheGridIsBounded) {
  EXPECT_THROW(ExpandGrid({}), std::invalid_argument);
  EXPECT_THROW(ExpandGrid({{"step_s", {"0.01"}}, {"step_s", {"0.02"}}}), std::invalid_argument);
  std::vector<std::string> hundred;
  for (int i = 0; i < 100; ++i) hundred.push_back(std::to_string(i + 1));
  EXPECT_EQ(ExpandGrid({{"duration_s", hundred}, {"plant_substeps", hundred}}).size(), 10000u);
  try {
    ExpandGrid(
        {{"duration_s", hundred}, {"plant_substeps", hundred}, {"step_s", {"0.01", "0.02"}}});
    FAIL() << "20000 runs were accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr("more than 10000 runs"));
  }
}

TEST(Sweep, ARunIsConvoySimWithItsValuesIntoItsOwnDirectory) {
  SweepOptions options;
  options.scenario_path = "/s/paper sim.pbtxt";
  options.out_dir = "/out";
  options.plant = run::PlantKind::kBullet;
  const SweepRun run{"run-0003", {{"controller.type", "SLIDING_MODE"}, {"step_s", "0.02"}}};
  EXPECT_EQ(SweepRunArgs("/usr/bin/convoy", options, run),
            (std::vector<std::string>{"/usr/bin/convoy", "sim", "/s/paper sim.pbtxt", "--set",
                                      "controller.type=SLIDING_MODE", "--set", "step_s=0.02",
                                      "--out", "/out/runs/run-0003", "--plant", "bullet", "--quiet",
                                      "--no-csv", "--no-record"}));
  options.keep_records = true;
  EXPECT_EQ(SweepRunArgs("/usr/bin/convoy", options, run).back(), "--no-csv");
}

// What `sh -c 'printf "%s\n" COMMAND'` makes of a command line: its words, one per line.
std::vector<std::string> ShellWords(const std::string& command) {
  const std::string script = "printf '%s\\n' " + command;
  const std::string shell = "sh -c " + ShellCommand({script});
  FILE* pipe = popen(shell.c_str(), "r");
  std::vector<std::string> words;
  if (pipe == nullptr) return words;
  char line[256];
  while (std::fgets(line, sizeof line, pipe) != nullptr) {
    std::string word(line);
    if (!word.empty() && word.back() == '\n') word.pop_back();
    words.push_back(word);
  }
  pclose(pipe);
  return words;
}

TEST(Sweep, EmittedCommandsGiveAShellTheSameWords) {
  const std::vector<std::string> args{"/opt/convoy/bin/convoy",
                                      "sim",
                                      "/a dir/it's.pbtxt",
                                      "--set",
                                      "name=a b;c",
                                      "--set",
                                      "x=$HOME",
                                      "--out",
                                      "/o/runs/run-0001"};
  EXPECT_EQ(ShellCommand({"convoy", "sim", "a.pbtxt", "--set", "step_s=0.01"}),
            "convoy sim a.pbtxt --set step_s=0.01");
  EXPECT_EQ(ShellWords(ShellCommand(args)), args);
}

}  // namespace
}  // namespace convoy::launcher
