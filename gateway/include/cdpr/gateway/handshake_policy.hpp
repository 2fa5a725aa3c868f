#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/token_store.hpp"

namespace cdpr::gateway {

// The parts of a WebSocket upgrade request the gateway decides on.
struct UpgradeRequest {
  std::string_view target;        // request target, e.g. "/?token=abc"
  std::string_view authorization; // Authorization header value, empty if absent
  std::string_view subprotocols;  // Sec-WebSocket-Protocol header value, empty if absent
  std::optional<Identity> session{}; // the identity of the request's login-session cookie, if live
  bool session_cookie_stale = false; // a session cookie came, but its session expired or was revoked
};

struct UpgradeAccepted {
  Identity identity;
  std::string subprotocol; // the one to answer with
  std::string token{};     // the token it authenticated with; empty for a session or anonymous
};

struct UpgradeRefused {
  unsigned http_status = 400; // 400 bad subprotocol, 401 missing or wrong token
  std::string reason;         // body of the HTTP answer and the log line
  bool failed_login = false;  // a wrong token (counts against the client address)
};

using UpgradeDecision = std::variant<UpgradeAccepted, UpgradeRefused>;

// Decides on an upgrade: the subprotocol must be foxglove.websocket.v1 or foxglove.sdk.v1 (the
// first offered of those wins); the token comes from the `token` query parameter or an
// `Authorization: Bearer` header (both given: they must agree). Without a token the client is an
// anonymous viewer if `allow_anonymous_viewers`, else refused with 401. A wrong token is 401.
// A token given decides alone; without one, a live login session (cookie) authenticates, and a
// stale session cookie is 401 ("session expired or revoked"), so the page asks for a new login.
[[nodiscard]] UpgradeDecision decide_upgrade(const UpgradeRequest& request, const TokenStore& tokens,
                                             bool allow_anonymous_viewers);

// May a request with this Origin header use the gateway? Yes when there is none (not a browser:
// Foxglove Studio desktop, scripts), when it is the gateway's own origin (scheme of the listener,
// `host` of the request's Host header) or one of `allowed` (exact "scheme://host[:port]",
// case-insensitive). "null" and everything else: no.
[[nodiscard]] bool origin_allowed(std::string_view origin, std::string_view host, bool tls,
                                  const std::vector<std::string>& allowed);

// Value of cookie `name` in a Cookie header ("a=1; cdpr_session=abc"), or nullopt.
[[nodiscard]] std::optional<std::string> cookie_value(std::string_view cookie_header, std::string_view name);

// The token of an "Authorization: Bearer <token>" value; nullopt when absent or not Bearer.
[[nodiscard]] std::optional<std::string> bearer_token(std::string_view authorization);

// Value of query parameter `key` in `target`, percent-decoded; nullopt if absent or malformed.
[[nodiscard]] std::optional<std::string> query_parameter(std::string_view target, std::string_view key);

} // namespace cdpr::gateway
