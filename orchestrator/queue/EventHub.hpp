#pragma once
/// @file EventHub.hpp
/// Job state and progress changes as a numbered stream, for GET /api/v1/events (server-sent
/// events): the queue publishes each change it commits; a reader waits for the events after the
/// last one it saw. The most recent kKeep events are kept, so a reader that falls behind skips
/// to them instead of holding the writer.
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

namespace poreflow::queue {

class EventHub {
 public:
  static constexpr std::size_t kKeep = 1024;

  /// Stores {"seq": n, ...event} and wakes the readers.
  void publish(nlohmann::json event);
  /// The events numbered above `after`, waiting up to `wait_s` for one; empty on timeout or
  /// once closed.
  std::vector<nlohmann::json> after(std::uint64_t after, double wait_s);
  /// The number of the last event published (0: none yet).
  std::uint64_t last() const;
  /// Wakes every reader for good (the server is stopping).
  void close();
  bool closed() const;

 private:
  mutable std::mutex m_mutex;
  std::condition_variable m_changed;
  std::deque<nlohmann::json> m_events;
  std::uint64_t m_seq = 0;
  bool m_closed = false;
};

}  // namespace poreflow::queue
