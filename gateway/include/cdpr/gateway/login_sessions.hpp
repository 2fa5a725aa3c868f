#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cdpr/gateway/identity.hpp"

namespace cdpr::gateway {

// Login sessions: a token exchanged once (POST /api/session) for a random session id that the
// browser keeps in an HttpOnly cookie, so the token leaves the address bar and the WebSocket URL.
//
// A session ends when its lifetime has passed, when it is revoked (logout, or the token that made
// it is gone from a reloaded token file), or when more than `max_sessions` exist (the oldest goes).
// The lifetime is not extended by use: a WebSocket opened with the session is closed when it ends
// (1008 "session expired", websocket_session.hpp).
// Ids are 32 random bytes (hex); lookups compare against every live session in constant time per
// entry. Thread-safe.
class LoginSessions {
public:
  using Clock = std::chrono::steady_clock;

  LoginSessions(std::chrono::seconds lifetime, std::size_t max_sessions);

  // A new session for `identity`, made with `token`; returns its id.
  [[nodiscard]] std::string create(const Identity& identity, std::string token, Clock::time_point now);
  // The identity of a live session, or nullopt (unknown, expired or revoked).
  [[nodiscard]] std::optional<Identity> find(std::string_view id, Clock::time_point now) const;
  // When a live session ends by its lifetime, or nullopt (unknown, expired or revoked).
  [[nodiscard]] std::optional<Clock::time_point> expiry(std::string_view id, Clock::time_point now) const;
  // Ends one session; true if it existed.
  bool revoke(std::string_view id);
  // Ends every session whose token no longer grants the same identity (`still_valid` is asked
  // with the token and the identity); returns how many ended.
  std::size_t revoke_unless(const std::function<bool(const std::string& token, const Identity& identity)>& still_valid);

  [[nodiscard]] std::chrono::seconds lifetime() const { return lifetime_; }
  [[nodiscard]] std::size_t size() const;

private:
  struct Session {
    std::string id;
    std::string token;
    Identity identity;
    Clock::time_point expires;
  };
  void drop_expired(Clock::time_point now);

  const std::chrono::seconds lifetime_;
  const std::size_t max_sessions_;
  mutable std::mutex mutex_;
  std::vector<Session> sessions_; // oldest first
};

// 32 random bytes from the kernel's generator, as 64 hex digits. Throws std::runtime_error when
// /dev/urandom cannot be read.
[[nodiscard]] std::string random_session_id();

// Compares in time that depends only on the lengths, never on where the first difference is.
[[nodiscard]] bool constant_time_equal(std::string_view a, std::string_view b);

} // namespace cdpr::gateway
