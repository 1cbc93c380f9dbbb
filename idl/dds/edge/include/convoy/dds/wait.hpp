#pragma once
// Setup-time waiting for discovery: WaitForMatched(endpoint, count, timeout) polls an
// endpoint's matched count (Writer<T>::MatchedReaderCount / Reader<T>::MatchedWriterCount).
// Never call this from the control loop.
#include <chrono>
#include <thread>

namespace convoy::dds {

// True once `matched_count()` >= `count`; false after `timeout`. Polls every 5 ms.
template <typename MatchedCountFn>
bool WaitUntilMatched(MatchedCountFn&& matched_count, int count,
                      std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (matched_count() >= count) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// For any endpoint with MatchedCount() (Writer<T>, Reader<T>).
template <typename Endpoint>
bool WaitForMatched(const Endpoint& endpoint, int count, std::chrono::milliseconds timeout) {
  return WaitUntilMatched([&endpoint] { return endpoint.MatchedCount(); }, count, timeout);
}

}  // namespace convoy::dds
