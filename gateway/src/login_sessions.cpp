#include "cdpr/gateway/login_sessions.hpp"

#include <array>
#include <fstream>
#include <stdexcept>

namespace cdpr::gateway {

bool constant_time_equal(std::string_view a, std::string_view b) {
  unsigned char difference = a.size() == b.size() ? 0 : 1;
  const std::size_t n = a.size() < b.size() ? a.size() : b.size();
  for (std::size_t i = 0; i < n; ++i) {
    difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  }
  return difference == 0;
}

std::string random_session_id() {
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  std::array<unsigned char, 32> bytes{};
  urandom.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!urandom) {
    throw std::runtime_error("login sessions: cannot read /dev/urandom");
  }
  static constexpr char digits[] = "0123456789abcdef";
  std::string id;
  id.reserve(2 * bytes.size());
  for (const unsigned char b : bytes) {
    id.push_back(digits[b >> 4]);
    id.push_back(digits[b & 0x0f]);
  }
  return id;
}

LoginSessions::LoginSessions(std::chrono::seconds lifetime, std::size_t max_sessions)
    : lifetime_(lifetime), max_sessions_(max_sessions) {}

void LoginSessions::drop_expired(Clock::time_point now) {
  std::erase_if(sessions_, [now](const Session& session) { return session.expires <= now; });
}

std::string LoginSessions::create(const Identity& identity, std::string token, Clock::time_point now) {
  std::string id = random_session_id();
  const std::lock_guard lock(mutex_);
  drop_expired(now);
  while (sessions_.size() >= max_sessions_) {
    sessions_.erase(sessions_.begin());
  }
  sessions_.push_back(Session{id, std::move(token), identity, now + lifetime_});
  return id;
}

std::optional<Identity> LoginSessions::find(std::string_view id, Clock::time_point now) const {
  std::optional<Identity> found;
  const std::lock_guard lock(mutex_);
  for (const auto& session : sessions_) {
    if (constant_time_equal(session.id, id) && session.expires > now && !found) {
      found = session.identity;
    }
  }
  return found;
}

std::optional<LoginSessions::Clock::time_point> LoginSessions::expiry(std::string_view id,
                                                                   Clock::time_point now) const {
  std::optional<Clock::time_point> found;
  const std::lock_guard lock(mutex_);
  for (const auto& session : sessions_) {
    if (constant_time_equal(session.id, id) && session.expires > now && !found) {
      found = session.expires;
    }
  }
  return found;
}

bool LoginSessions::revoke(std::string_view id) {
  const std::lock_guard lock(mutex_);
  return std::erase_if(sessions_, [id](const Session& session) { return constant_time_equal(session.id, id); }) > 0;
}

std::size_t LoginSessions::revoke_unless(
    const std::function<bool(const std::string& token, const Identity& identity)>& still_valid) {
  const std::lock_guard lock(mutex_);
  return std::erase_if(sessions_,
                       [&](const Session& session) { return !still_valid(session.token, session.identity); });
}

std::size_t LoginSessions::size() const {
  const std::lock_guard lock(mutex_);
  return sessions_.size();
}

} // namespace cdpr::gateway
