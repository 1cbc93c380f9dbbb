#pragma once
// The robots of a chain 1 <- 2 <- ... <- n (robot k follows robot k - 1), with the scenario's
// default formation, for the formation-plan and health-monitor tests.
#include <vector>

#include "convoy/supervisor/formation_plan.hpp"

namespace convoy::supervisor::testing {

inline std::vector<ConfiguredRobot> ChainRobots(int n) {
  std::vector<ConfiguredRobot> robots;
  for (int id = 1; id <= n; ++id) {
    ConfiguredRobot robot;
    robot.id = id;
    if (id > 1) robot.leader_id = id - 1;
    robots.push_back(robot);
  }
  return robots;
}

}  // namespace convoy::supervisor::testing
