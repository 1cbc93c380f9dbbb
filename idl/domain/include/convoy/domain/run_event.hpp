#pragma once
// Something that happened during a run, with its sim time: what summary.json's "events", the
// run record's Event and the wire's msg::RunEvent hold.
#include <string>

#include "convoy/domain/enums.hpp"

namespace convoy::domain {

struct RunEvent {
  double t_s = 0.0;
  EventKind kind = EventKind::kRobotLost;
  int robot_id = 0;  // 0: not about one robot
  std::string detail;
};

}  // namespace convoy::domain
