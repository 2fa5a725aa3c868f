#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "cdpr/gateway/identity.hpp"
#include "cdpr/gateway/token_store.hpp"

namespace cdpr::gateway {

// The parts of a WebSocket upgrade request the gateway decides on.
struct UpgradeRequest {
  std::string_view target;        // request target, e.g. "/?token=abc"
  std::string_view authorization; // Authorization header value, empty if absent
  std::string_view subprotocols;  // Sec-WebSocket-Protocol header value, empty if absent
};

struct UpgradeAccepted {
  Identity identity;
  std::string subprotocol; // the one to answer with
};

struct UpgradeRefused {
  unsigned http_status = 400; // 400 bad subprotocol, 401 missing or wrong token
  std::string reason;         // body of the HTTP answer and the log line
};

using UpgradeDecision = std::variant<UpgradeAccepted, UpgradeRefused>;

// Decides on an upgrade: the subprotocol must be foxglove.websocket.v1 or foxglove.sdk.v1 (the
// first offered of those wins); the token comes from the `token` query parameter or an
// `Authorization: Bearer` header (both given: they must agree). Without a token the client is an
// anonymous viewer if `allow_anonymous_viewers`, else refused with 401. A wrong token is 401.
[[nodiscard]] UpgradeDecision decide_upgrade(const UpgradeRequest& request, const TokenStore& tokens,
                                             bool allow_anonymous_viewers);

// Value of query parameter `key` in `target`, percent-decoded; nullopt if absent or malformed.
[[nodiscard]] std::optional<std::string> query_parameter(std::string_view target, std::string_view key);

} // namespace cdpr::gateway
