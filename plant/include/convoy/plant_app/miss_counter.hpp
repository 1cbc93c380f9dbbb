#pragma once
// Deadline misses per robot, for the lockstep and the real-time loops alike: each tick, every
// robot either missed it (no torques in time while it was waited for) or not; a miss after a
// tick without one starts a streak (the plant reports one deadline_miss event per streak).
// No allocation after construction, no throw.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace convoy::plant_app {

class MissCounter {
 public:
  explicit MissCounter(std::size_t robots)
      : missed_(robots, 0), consecutive_(robots, 0), misses_(robots, 0) {}

  // Robot `index`'s outcome of the tick just ended.
  void Count(std::size_t index, bool missed) {
    missed_[index] = missed ? 1 : 0;
    if (missed) {
      ++consecutive_[index];
      ++misses_[index];
      ++total_;
    } else {
      consecutive_[index] = 0;
    }
  }

  // A new tick begins: nobody has missed it yet (streaks go on).
  void BeginTick() { std::fill(missed_.begin(), missed_.end(), 0); }

  std::size_t size() const { return missed_.size(); }
  // Of the last counted tick: whether the robot missed it, and whether that miss started a
  // streak (it had not missed the tick before).
  bool missed(std::size_t index) const { return missed_[index] != 0; }
  bool streak_started(std::size_t index) const { return missed(index) && consecutive_[index] == 1; }
  std::uint64_t consecutive_misses(std::size_t index) const { return consecutive_[index]; }
  std::uint64_t deadline_misses(std::size_t index) const { return misses_[index]; }
  const std::vector<std::uint64_t>& deadline_misses() const { return misses_; }
  std::uint64_t total() const { return total_; }

 private:
  std::vector<char> missed_;
  std::vector<std::uint64_t> consecutive_, misses_;
  std::uint64_t total_ = 0;
};

}  // namespace convoy::plant_app
