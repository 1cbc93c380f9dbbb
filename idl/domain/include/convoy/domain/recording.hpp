#pragma once
// What a run's recorder wrote: `convoy sim`'s in-process sink, or convoy-record as it reported
// over DDS (msg::RecordSummary). A gap is a tick of a robot in the convoy of which the record
// has no sample; on a lockstep run there must be none.
#include <cstdint>
#include <map>
#include <string>

namespace convoy::domain {

struct RecordingSummary {
  std::string recorder;     // "convoy sim" or "convoy-record"
  std::string record_path;  // as the recorder named it
  std::int64_t ticks_written = 0;
  std::map<int, std::int64_t> gaps_per_robot;  // every robot of the scenario

  std::int64_t total_gaps() const {
    std::int64_t total = 0;
    for (const auto& [id, gaps] : gaps_per_robot) total += gaps;
    return total;
  }
};

}  // namespace convoy::domain
