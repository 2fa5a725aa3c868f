#include "cdpr/gateway/handshake_policy.hpp"

#include "cdpr/gateway/foxglove_protocol.hpp"

namespace cdpr::gateway {
namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) {
    text.remove_prefix(1);
  }
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) {
    text.remove_suffix(1);
  }
  return text;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

std::optional<std::string> percent_decode(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%') {
      if (i + 2 >= text.size()) {
        return std::nullopt;
      }
      const int high = hex_value(text[i + 1]);
      const int low = hex_value(text[i + 2]);
      if (high < 0 || low < 0) {
        return std::nullopt;
      }
      out.push_back(static_cast<char>(high * 16 + low));
      i += 2;
    } else if (text[i] == '+') {
      out.push_back(' ');
    } else {
      out.push_back(text[i]);
    }
  }
  return out;
}

std::optional<std::string_view> choose_subprotocol(std::string_view header) {
  while (!header.empty()) {
    const std::size_t comma = header.find(',');
    const std::string_view offered = trim(header.substr(0, comma));
    if (offered == foxglove::subprotocol_websocket_v1 || offered == foxglove::subprotocol_sdk_v1) {
      return offered;
    }
    if (comma == std::string_view::npos) {
      break;
    }
    header.remove_prefix(comma + 1);
  }
  return std::nullopt;
}

bool equal_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
    if (lower(a[i]) != lower(b[i])) {
      return false;
    }
  }
  return true;
}

} // namespace

bool origin_allowed(std::string_view origin, std::string_view host, bool tls, const std::vector<std::string>& allowed) {
  origin = trim(origin);
  if (origin.empty()) {
    return true;
  }
  const std::string own = std::string(tls ? "https://" : "http://") + std::string(trim(host));
  if (!trim(host).empty() && equal_ignoring_case(origin, own)) {
    return true;
  }
  for (const auto& entry : allowed) {
    if (equal_ignoring_case(origin, entry)) {
      return true;
    }
  }
  return false;
}

std::optional<std::string> cookie_value(std::string_view cookie_header, std::string_view name) {
  while (!cookie_header.empty()) {
    const std::size_t semicolon = cookie_header.find(';');
    const std::string_view pair = trim(cookie_header.substr(0, semicolon));
    const std::size_t equals = pair.find('=');
    if (equals != std::string_view::npos && trim(pair.substr(0, equals)) == name) {
      return std::string(trim(pair.substr(equals + 1)));
    }
    if (semicolon == std::string_view::npos) {
      break;
    }
    cookie_header.remove_prefix(semicolon + 1);
  }
  return std::nullopt;
}

std::optional<std::string> bearer_token(std::string_view authorization) {
  authorization = trim(authorization);
  constexpr std::string_view bearer = "Bearer ";
  if (authorization.size() <= bearer.size() || authorization.substr(0, bearer.size()) != bearer) {
    return std::nullopt;
  }
  return std::string(trim(authorization.substr(bearer.size())));
}

std::optional<std::string> query_parameter(std::string_view target, std::string_view key) {
  const std::size_t question = target.find('?');
  if (question == std::string_view::npos) {
    return std::nullopt;
  }
  std::string_view query = target.substr(question + 1);
  const std::size_t fragment = query.find('#');
  query = query.substr(0, fragment);
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t equals = pair.find('=');
    const auto name = percent_decode(pair.substr(0, equals));
    if (name && *name == key) {
      return equals == std::string_view::npos ? std::optional<std::string>{std::string{}}
                                              : percent_decode(pair.substr(equals + 1));
    }
    if (amp == std::string_view::npos) {
      break;
    }
    query.remove_prefix(amp + 1);
  }
  return std::nullopt;
}

UpgradeDecision decide_upgrade(const UpgradeRequest& request, const TokenStore& tokens,
                               bool allow_anonymous_viewers) {
  const auto subprotocol = choose_subprotocol(request.subprotocols);
  if (!subprotocol) {
    return UpgradeRefused{400, "unsupported WebSocket subprotocol '" +
                                   std::string(request.subprotocols.substr(0, 128)) + "': expected " +
                                   std::string(foxglove::subprotocol_websocket_v1) + " or " +
                                   std::string(foxglove::subprotocol_sdk_v1)};
  }

  std::optional<std::string> header_token;
  const std::string_view authorization = trim(request.authorization);
  if (!authorization.empty()) {
    constexpr std::string_view bearer = "Bearer ";
    if (authorization.size() <= bearer.size() || authorization.substr(0, bearer.size()) != bearer) {
      return UpgradeRefused{401, "Authorization header must be 'Bearer <token>'", true};
    }
    header_token = std::string(trim(authorization.substr(bearer.size())));
  }
  const std::optional<std::string> query_token = query_parameter(request.target, "token");
  if (header_token && query_token && *header_token != *query_token) {
    return UpgradeRefused{401, "the token query parameter and the Authorization header disagree", true};
  }
  const std::optional<std::string>& token = header_token ? header_token : query_token;

  if ((!token || token->empty()) && request.session) {
    return UpgradeAccepted{*request.session, std::string(*subprotocol), {}};
  }
  if ((!token || token->empty()) && request.session_cookie_stale) {
    return UpgradeRefused{401, "login session expired or revoked: log in again", false};
  }
  if (!token || token->empty()) {
    if (!allow_anonymous_viewers) {
      return UpgradeRefused{401, "a token is required (query parameter 'token' or 'Authorization: Bearer')"};
    }
    return UpgradeAccepted{Identity{Role::viewer, "anonymous", false}, std::string(*subprotocol), {}};
  }
  auto identity = tokens.authenticate(*token);
  if (!identity) {
    return UpgradeRefused{401, "invalid token", true};
  }
  return UpgradeAccepted{std::move(*identity), std::string(*subprotocol), *token};
}

} // namespace cdpr::gateway
