#include "orchestrator/queue/EventHub.hpp"

#include <chrono>

namespace poreflow::queue {

void EventHub::publish(nlohmann::json event) {
  {
    std::lock_guard lock(m_mutex);
    event["seq"] = ++m_seq;
    m_events.push_back(std::move(event));
    if (m_events.size() > kKeep) m_events.pop_front();
  }
  m_changed.notify_all();
}

std::vector<nlohmann::json> EventHub::after(std::uint64_t after, double wait_s) {
  std::unique_lock lock(m_mutex);
  m_changed.wait_for(lock, std::chrono::duration<double>(wait_s), [&] { return m_closed || m_seq > after; });
  std::vector<nlohmann::json> out;
  if (m_closed) return out;
  for (const auto& e : m_events)
    if (e["seq"].get<std::uint64_t>() > after) out.push_back(e);
  return out;
}

std::uint64_t EventHub::last() const {
  std::lock_guard lock(m_mutex);
  return m_seq;
}

void EventHub::close() {
  {
    std::lock_guard lock(m_mutex);
    m_closed = true;
  }
  m_changed.notify_all();
}

bool EventHub::closed() const {
  std::lock_guard lock(m_mutex);
  return m_closed;
}

}  // namespace poreflow::queue
