#pragma once
// EventRepeats: tells a run event seen before (same sim-time stamp, kind, robot and detail)
// from a new one. The event topic is transient-local, so a participant that rejoined the domain
// with a fresh one (the recorder, or the supervisor, whose fresh event writer writes its whole
// history again) delivers events its readers already have: the recorder's record and the
// plant's summary.json keep each once. Remembers at most `capacity` events, forgetting the
// oldest first, so its memory is bounded whatever arrives.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <set>
#include <string>
#include <string_view>

namespace convoy::domain {

class EventRepeats {
 public:
  static constexpr std::size_t kDefaultCapacity = 16384;
  explicit EventRepeats(std::size_t capacity = kDefaultCapacity) : capacity_(capacity) {}

  // True the first time an event is seen (and remembers it), false for a repeat.
  bool FirstTime(std::int64_t stamp_ns, std::string_view kind, std::uint32_t robot_id,
                 std::string_view detail) {
    std::string key = std::to_string(stamp_ns);
    key += '\0';
    key += kind;
    key += '\0';
    key += std::to_string(robot_id);
    key += '\0';
    key += detail;
    if (!seen_.insert(key).second) return false;
    order_.push_back(std::move(key));
    if (order_.size() > capacity_) {
      seen_.erase(order_.front());
      order_.pop_front();
    }
    return true;
  }

 private:
  std::size_t capacity_;
  std::set<std::string> seen_;
  std::deque<std::string> order_;  // oldest first
};

}  // namespace convoy::domain
