#pragma once
// What the supervisor assigns a robot: its role in the convoy and its reference. The domain
// struct behind msg::Assignment (idl/dds/convoy.idl); conversions in convoy/convert/wire.hpp.
#include <cstdint>

#include "convoy/control/trajectory.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::domain {

// The highest epoch a supervisor ever assigns. Epochs start at 1 and bump by one per
// re-chaining, so 2^31 - 1 of them are beyond any run (seven years at ten re-chainings a
// second). An assignment above it is a forgery or corruption and is refused on the way in
// (convert::FromMsg): without the bound, one assignment of epoch 2^32 - 1 would pin its robot
// for good, as no supervisor's epoch could ever exceed it. Plain DDS authenticates nobody, so a
// forger who stays below the bound is still obeyed: that takes DDS Security (--secure).
inline constexpr std::uint32_t kMaxAssignmentEpoch = 0x7fff'ffffu;

// Remark 1 of the paper: every follower may lead the next robot of the chain.
struct Assignment {
  Role role = Role::kOut;
  int leader_id = 0;                      // followers only
  control::Trajectory trajectory;         // leaders only: q*(t)
  control::FormationReference formation;  // followers only: eta*(t)
  std::uint32_t epoch = 0;                // bumps on every re-chaining
};

}  // namespace convoy::domain
