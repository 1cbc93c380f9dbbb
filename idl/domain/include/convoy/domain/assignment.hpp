#pragma once
// What the supervisor assigns a robot: its role in the convoy and its reference. The domain
// struct behind msg::Assignment (idl/dds/convoy.idl); conversions in convoy/convert/wire.hpp.
#include <cstdint>

#include "convoy/control/trajectory.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::domain {

// Remark 1 of the paper: every follower may lead the next robot of the chain.
struct Assignment {
  Role role = Role::kOut;
  int leader_id = 0;                      // followers only
  control::Trajectory trajectory;         // leaders only: q*(t)
  control::FormationReference formation;  // followers only: eta*(t)
  std::uint32_t epoch = 0;                // bumps on every re-chaining
};

}  // namespace convoy::domain
