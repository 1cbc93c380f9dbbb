#pragma once
// SupervisorEdge: the supervisor's DDS entities, one participant's worth (a rejoin makes a
// second one; see supervisor_app.hpp). Private to supervisor_app.cpp and supervisor_roles.cpp.
#include <memory>

#include "convoy/dds/edge.hpp"
#include "convoy/msg/convoy.h"
#include "convoy/supervisor/supervisor_app.hpp"

namespace convoy::supervisor {

// Members are destroyed in reverse order: readers, writers, then the participant (Participant
// checks the order).
struct SupervisorEdge {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<msg::Assignment>> assignment_writer;
  std::unique_ptr<dds::Writer<msg::RunEvent>> event_writer;
  std::unique_ptr<dds::Reader<msg::PlantStatus>> plant_status_reader;
  std::unique_ptr<dds::Reader<msg::Command>> command_reader;
  std::unique_ptr<dds::Reader<msg::AgentStatus>> status_reader;
  std::unique_ptr<dds::Reader<msg::Assignment>> assignment_reader;
  std::unique_ptr<dds::Reader<msg::RunEvent>> event_reader;

  // Whether each reader matched as many writers, and each writer as many readers, as the
  // replaced participant's counterpart did.
  bool MatchesAsManyAs(const SupervisorEdge& replaced) const {
    const auto count = [](const auto& endpoint) { return endpoint ? endpoint->MatchedCount() : 0; };
    return count(assignment_writer) >= count(replaced.assignment_writer) &&
           count(event_writer) >= count(replaced.event_writer) &&
           count(plant_status_reader) >= count(replaced.plant_status_reader) &&
           count(command_reader) >= count(replaced.command_reader) &&
           count(status_reader) >= count(replaced.status_reader) &&
           count(assignment_reader) >= count(replaced.assignment_reader) &&
           count(event_reader) >= count(replaced.event_reader);
  }

  // No more callbacks from this edge after this.
  void StopReading() {
    event_reader.reset();
    assignment_reader.reset();
    status_reader.reset();
    command_reader.reset();
    plant_status_reader.reset();
  }
};

}  // namespace convoy::supervisor
