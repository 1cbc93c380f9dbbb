#pragma once
// What the in-process recorder tests send it: the agents' answers (forwarded by the plant, in
// batches) and the plant's status.
#include <unistd.h>

#include <cstdint>
#include <initializer_list>

#include "convoy/dds/edge.hpp"

namespace convoy::recorder::testing {

inline std::uint32_t TestDomainId() {
  static const dds::DomainClaim claim =
      dds::DomainClaim::ClaimFree(150, 229, static_cast<std::uint32_t>(getpid()));
  return claim.domain_id();
}

// Robot 1 leads, robot 2 follows it.
inline msg::WheelTorques Answer(std::uint32_t robot_id, std::uint64_t tick) {
  msg::WheelTorques torques;
  torques.robot_id(robot_id);
  torques.tick(tick);
  torques.role(robot_id == 1 ? msg::ROLE_LEADER : msg::ROLE_FOLLOWER);
  torques.leader_id(robot_id == 1 ? 0 : 1);
  torques.tau1_nm(0.1);
  torques.tau2_nm(-0.2);
  torques.tau3_nm(0.3);
  return torques;
}

// The answers as the plant forwards them to the recorder.
inline msg::AnswerBatch Batch(std::uint64_t sequence,
                              std::initializer_list<msg::WheelTorques> answers) {
  msg::AnswerBatch batch;
  batch.sequence_number(sequence);
  batch.answers().assign(answers.begin(), answers.end());
  return batch;
}

inline msg::PlantStatus Status(std::uint64_t ticks_done, bool finished) {
  msg::PlantStatus status;
  status.tick(ticks_done);
  status.finished(finished);
  return status;
}

// The plant and the agents of a test, in one participant of the test's domain.
inline dds::ParticipantConfig PlantAndAgentsConfig(std::uint32_t domain_id) {
  dds::ParticipantConfig config;
  config.domain_id = domain_id;
  config.profiles_file = dds::ResolveProfilesFile();
  config.participant_profile = dds::kDefaultParticipantProfile;
  config.name = "test-plant-and-agents";
  return config;
}

}  // namespace convoy::recorder::testing
