#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

namespace cdpr::gateway {

class WebSocketSession;
class HttpSession;

// The connected WebSocket sessions. Thread-safe; the lock only guards the map itself.
class SessionRegistry {
public:
  explicit SessionRegistry(std::size_t max_sessions) : max_sessions_(max_sessions) {}

  // False (and nothing added) when the registry is full.
  [[nodiscard]] bool add(std::uint64_t id, const std::shared_ptr<WebSocketSession>& session) {
    const std::lock_guard lock(mutex_);
    if (sessions_.size() >= max_sessions_) {
      return false;
    }
    sessions_.emplace(id, session);
    return true;
  }

  void remove(std::uint64_t id) {
    const std::lock_guard lock(mutex_);
    sessions_.erase(id);
  }

  [[nodiscard]] std::vector<std::shared_ptr<WebSocketSession>> sessions() const {
    std::vector<std::shared_ptr<WebSocketSession>> live;
    const std::lock_guard lock(mutex_);
    live.reserve(sessions_.size());
    for (const auto& [id, weak] : sessions_) {
      if (auto session = weak.lock()) {
        live.push_back(std::move(session));
      }
    }
    return live;
  }

  [[nodiscard]] std::size_t size() const {
    const std::lock_guard lock(mutex_);
    return sessions_.size();
  }

  [[nodiscard]] bool full() const { return size() >= max_sessions_; }

private:
  const std::size_t max_sessions_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, std::weak_ptr<WebSocketSession>> sessions_;
};

// The HTTP connections that are not (yet) WebSocket sessions, so that stopping the gateway can
// close them in order (TLS close_notify). Thread-safe.
class HttpConnectionRegistry {
public:
  void add(std::uint64_t id, const std::shared_ptr<HttpSession>& connection) {
    const std::lock_guard lock(mutex_);
    connections_.emplace(id, connection);
  }
  void remove(std::uint64_t id) {
    const std::lock_guard lock(mutex_);
    connections_.erase(id);
  }
  [[nodiscard]] std::vector<std::shared_ptr<HttpSession>> connections() const {
    std::vector<std::shared_ptr<HttpSession>> live;
    const std::lock_guard lock(mutex_);
    for (const auto& [id, weak] : connections_) {
      if (auto connection = weak.lock()) {
        live.push_back(std::move(connection));
      }
    }
    return live;
  }
  [[nodiscard]] std::size_t size() const {
    const std::lock_guard lock(mutex_);
    return connections_.size();
  }

private:
  mutable std::mutex mutex_;
  std::map<std::uint64_t, std::weak_ptr<HttpSession>> connections_;
};

} // namespace cdpr::gateway
